"""`--cluster-security FILE`: a run on a Dask cluster that requires TLS with client
certificates (issue 10). The certificates are a throwaway CA made with openssl for the test."""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from helpers import assert_one_line_error, run_main
from helpers.search import write_config
from modbot.storage import RunStore

pytest.importorskip("dask.distributed")
pytestmark = pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")


def _openssl(*args: str, cwd: Path) -> None:
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True, timeout=60)


@pytest.fixture(scope="module")
def tls_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """ca.pem, and cert.pem / key.pem signed by it (for 127.0.0.1), plus security.yaml."""
    d = tmp_path_factory.mktemp("tls")
    _openssl(
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "ca-key.pem",
        "-out",
        "ca.pem",
        "-days",
        "2",
        "-subj",
        "/CN=modbot test CA",
        cwd=d,
    )
    _openssl(
        "req", "-newkey", "rsa:2048", "-nodes", "-keyout", "key.pem", "-out", "req.csr", "-subj", "/CN=127.0.0.1", cwd=d
    )
    (d / "san.ext").write_text("subjectAltName=IP:127.0.0.1,DNS:localhost\n")
    _openssl(
        "x509",
        "-req",
        "-in",
        "req.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca-key.pem",
        "-CAcreateserial",
        "-out",
        "cert.pem",
        "-days",
        "2",
        "-extfile",
        "san.ext",
        cwd=d,
    )
    (d / "security.yaml").write_text("tls_ca_file: ca.pem\ntls_client_cert: cert.pem\ntls_client_key: key.pem\n")
    return d


@pytest.fixture(scope="module")
def tls_cluster(tls_files: Path) -> Iterator[str]:
    """A LocalCluster whose scheduler and workers accept TLS connections only."""
    from distributed import LocalCluster, Security

    files = {"tls_ca_file": str(tls_files / "ca.pem")}
    for role in ("client", "scheduler", "worker"):
        files[f"tls_{role}_cert"] = str(tls_files / "cert.pem")
        files[f"tls_{role}_key"] = str(tls_files / "key.pem")
    security = Security(require_encryption=True, **files)
    cluster = LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        protocol="tls://",
        host="127.0.0.1",
        security=security,
        dashboard_address=None,
    )
    try:
        assert cluster.scheduler_address.startswith("tls://")
        yield cluster.scheduler_address
    finally:
        cluster.close()


def test_a_run_on_a_tls_cluster_with_the_security_file(tmp_path: Path, tls_files: Path, tls_cluster: str) -> None:
    cfg = write_config(tmp_path / "c.yaml", evaluations=40)
    out = tmp_path / "run"
    r = run_main(
        "evolve",
        "--algorithm",
        "ea",
        "--config",
        cfg,
        "--seed",
        "2",
        "--out",
        out,
        "--quiet",
        "--cluster",
        tls_cluster,
        "--cluster-security",
        tls_files / "security.yaml",
    )
    assert r.returncode == 0, r.stderr
    assert f"Dask cluster {tls_cluster}" in r.stderr
    with RunStore.open(out) as store:
        assert store.status == "finished" and store.last_generation() is not None


def test_without_the_certificates_the_cluster_is_closed_and_nothing_is_created(
    tmp_path: Path, tls_files: Path, tls_cluster: str
) -> None:
    out = tmp_path / "run"
    assert_one_line_error(
        run_main("evolve", "--algorithm", "ea", "--out", out, "--cluster", tls_cluster),
        "cannot reach the Dask scheduler",
    )
    plain = tls_cluster.replace("tls://", "tcp://")
    assert_one_line_error(
        run_main(
            "evolve",
            "--algorithm",
            "ea",
            "--out",
            out,
            "--cluster",
            plain,
            "--cluster-security",
            tls_files / "security.yaml",
        ),
        "cannot reach the Dask scheduler",
    )
    assert not out.exists()


def test_a_security_file_is_checked_before_anything_starts(tmp_path: Path, tls_files: Path) -> None:
    bad = tmp_path / "s.yaml"
    bad.write_text(f"tls_ca_file: {tls_files / 'ca.pem'}\ntls_client_cert: nowhere.pem\n")
    out = tmp_path / "run"
    assert_one_line_error(
        run_main(
            "evolve", "--algorithm", "ea", "--out", out, "--cluster", "tls://127.0.0.1:8786", "--cluster-security", bad
        ),
        "nowhere.pem: no such TLS file",
    )
    assert not out.exists()
