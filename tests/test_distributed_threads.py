"""Workers the package did not start: a user-made LocalCluster gets suspopt's worker setup
(XLA's thread pool sized to the worker's dask threads before JAX starts there, checked in
the worker), its sweep equals the local one, a worker whose JAX started first is warned
about once; and addresses dask cannot connect to are refused in one line (issue 16 §4,
§5.5).  Real clusters and processes, no mocks."""

import json
import os
import subprocess
import sys
import warnings

import numpy as np
import pandas as pd
import pytest
from distributed import Client, LocalCluster

import suspopt as so
from suspopt.sweeps.distributed import connect, worker_threads

ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"


def _kwargs():
    roads = {s.name: s.road for s in so.reference_route().segments}
    return dict(road=roads, speed=np.array([60.0, 80.0, 100.0]) / 3.6,
                spring_stiffness=np.linspace(15400, 61600, 30),
                damping=np.linspace(1000, 9000, 40), chunk_size=64, progress=False)


def _local():
    df = so.sweep(so.reference_car().corner("front"), **_kwargs())
    df["road"] = df["road"].astype(str)
    return df


def _dataset(folder):
    import pyarrow.dataset as ds

    df = ds.dataset(folder, format="parquet").to_table().to_pandas()
    df["road"] = df["road"].astype(str)
    return df


def _set_pool_then_start_jax(threads):
    """In a worker: size XLA's pool to ``threads`` by hand and start JAX (as a user's earlier
    JAX work would), before suspopt's setup comes."""
    os.environ["PJRT_NPROC"] = str(threads)
    import jax.numpy as jnp

    return float(jnp.ones(4).sum())


def _page_faults_of_block_sized_arrays():
    """Minor page faults of 30 allocations of a 1 MiB array, each freed (as a sweep's
    block arrays are), after one to warm up: 256 faults each where freed memory goes back
    to the system.  (Not 4 MiB: numpy asks for transparent huge pages from 4 MiB on, and
    where the kernel had them free an array faulted in 2 pages, not 1024: this test failed
    that way, 90 faults for 30 arrays in one worker.)"""
    import resource

    np.ones(1 << 17).sum()
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(30):
        np.ones(1 << 17).sum()
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before


def test_user_made_cluster_sizes_xla_threads_in_its_workers(tmp_path):
    qc = so.reference_car().corner("front")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      env={"MALLOC_TRIM_THRESHOLD_": "65536"}) as cluster, \
            Client(cluster) as client:  # dask's nanny's own MALLOC_TRIM_THRESHOLD_, made sure
        client.wait_for_workers(2, timeout=60)
        before = client.run(worker_threads)
        assert all(not r["jax_started"] and r["PJRT_NPROC"] is None for r in before.values())
        faults_before = client.run(_page_faults_of_block_sized_arrays)
        assert min(faults_before.values()) > 30 * 200  # every array faulted in afresh
        with warnings.catch_warnings():
            warnings.simplefilter("error", so.SuspoptWarning)  # nothing to warn about
            summary = so.sweep(qc, scheduler=client, out=tmp_path / "grid", **_kwargs())
        after = client.run(worker_threads)
        faults_after = client.run(_page_faults_of_block_sized_arrays)
    assert summary.chunks > 2 and summary.rows == 30 * 40 * 9
    assert max(faults_after.values()) < 30 * 50  # freed block arrays reused (adaptive_malloc)
    assert len(after) == 2
    for r in after.values():  # read in each worker process
        assert r["dask_threads"] == 1 and r["jax_started_before_setup"] is False
        assert r["PJRT_NPROC"] == "1" and ONE_THREAD in r["XLA_FLAGS"]
        assert r["jax_started"] and r["xla_pool"] == 1  # one XLA thread, not one per core
        assert r["malloc"].startswith("mmap threshold 32 MiB")
    local = _local()
    pd.testing.assert_frame_equal(_dataset(tmp_path / "grid")[local.columns], local,
                                  check_exact=True)


def test_worker_whose_jax_started_first_is_warned_about_once(tmp_path):
    qc = so.reference_car().corner("front")
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        client.wait_for_workers(1, timeout=60)
        client.run(_set_pool_then_start_jax, 3)
        with pytest.warns(so.SuspoptWarning) as record:
            so.sweep(qc, scheduler=client, out=tmp_path / "a", **_kwargs())
            so.sweep(qc, scheduler=client, out=tmp_path / "b", **_kwargs())
        (r,) = client.run(worker_threads).values()
    ours = [w for w in record if issubclass(w.category, so.SuspoptWarning)]
    assert len(ours) == 1  # once, not once per sweep
    text = str(ours[0].message)
    assert "3 threads for 2 dask thread(s)" in text and "client.restart()" in text
    assert r["jax_started_before_setup"] is True and r["xla_pool"] == 3
    pd.testing.assert_frame_equal(_dataset(tmp_path / "b")[_local().columns], _local(),
                                  check_exact=True)


@pytest.mark.parametrize("threads", [1, 2])
def test_size_thread_pools_before_jax_starts(threads):
    """In a fresh process: sized before JAX starts, XLA's pool has exactly that many threads."""
    code = ("import json, suspopt\nfrom suspopt.sweeps.distributed import size_thread_pools, "
            f"worker_threads\nsize_thread_pools({threads})\nimport jax.numpy as jnp\n"
            "float(jnp.ones(3).sum())\nprint(json.dumps(worker_threads()))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("PJRT_NPROC", "XLA_FLAGS")}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    r = json.loads(res.stdout.strip().splitlines()[-1])
    assert r["PJRT_NPROC"] == str(threads) and r["xla_pool"] == threads
    assert (ONE_THREAD in (r["XLA_FLAGS"] or "")) == (threads == 1)


@pytest.mark.parametrize("address, why", [
    ("tls://127.0.0.1:1", "needs TLS certificates"),
    ("wss://127.0.0.1:1", "needs TLS certificates"),
    ("inproc://x", "inside its own process"),
    ("foo://127.0.0.1:1", "unknown scheme 'foo'"),
    ("ucx://127.0.0.1:1", "could not be reached"),
])
def test_unusable_addresses_are_refused_in_one_line(address, why):
    with pytest.raises(so.SuspoptError, match="scheduler") as info:
        with connect(address):
            pass
    text = str(info.value)
    assert address in text and why in text and "\n" not in text


def test_cli_tls_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys):
    from suspopt.cli import main

    out = tmp_path / "grid"
    code = main(["sweep", "--damping", "1000:9000:3", "--scheduler", "tls://127.0.0.1:1",
                 "--out", str(out)])
    _, err = capsys.readouterr()
    assert code == 2
    assert err.startswith("suspopt: error:") and len(err.strip().splitlines()) == 1
    assert "tls://127.0.0.1:1" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []
