"""The Dask cluster a run is sent to: its address, checked before anything is created, and
its TLS security (`--cluster-security FILE`).

Trust model (docs/search.md): whoever can reach a Dask scheduler can run any Python code on
its workers (and the scheduler runs what the workers send back), so a cluster belongs on a
network where every host that can reach its ports is trusted. TLS with client certificates
(``require_encryption``) closes the ports to everyone without a certificate signed by the
cluster's CA; it does not make an untrusted peer that holds one safe.

A security file is YAML, paths relative to the file::

    tls_ca_file: ca.pem           # the CA that signed every certificate of the cluster
    tls_client_cert: client.pem   # this machine's certificate ...
    tls_client_key: client-key.pem  # ... and its key (may be in the same file as the cert)
    # only for --cluster local (a LocalCluster started here with TLS); default: the client's
    tls_scheduler_cert: ...
    tls_scheduler_key: ...
    tls_worker_cert: ...
    tls_worker_key: ...

Without --cluster-security, Dask's own configuration (``distributed.comm.tls.*`` in
~/.config/dask/*.yaml or DASK_DISTRIBUTED__COMM__TLS__* variables) applies as usual.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from modbot.errors import ConfigError
from modbot.userfiles import parse_yaml, read_user_file
from modbot.validation import Value, excerpt

#: Schemes of a scheduler address modbot passes on to Dask (no scheme means tcp).
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
_ADDRESS = re.compile(r"^(?:(?P<scheme>[a-z]+)://)?(?P<host>\[[0-9a-fA-F:]+\]|[^\s:/\[\]]+):(?P<port>\d{1,5})$")
_KEYS = (
    "tls_ca_file",
    "tls_client_cert",
    "tls_client_key",
    "tls_scheduler_cert",
    "tls_scheduler_key",
    "tls_worker_cert",
    "tls_worker_key",
)


class ClusterError(ConfigError):
    """A --cluster address or a --cluster-security file that cannot be used."""


def check_address(address: str) -> str:
    """`address` when it is 'local' or SCHEME://HOST:PORT (or HOST:PORT); ClusterError otherwise."""
    if address == "local":
        return address
    match = _ADDRESS.match(address)
    hint = "give tcp://HOST:PORT (e.g. tcp://10.0.0.5:8786), tls://HOST:PORT, or 'local'"
    if match is None:
        raise ClusterError(f"--cluster {excerpt(address)} is not a scheduler address: {hint}")
    scheme = match.group("scheme") or "tcp"
    if scheme not in SCHEMES:
        raise ClusterError(f"--cluster {excerpt(address)}: unknown protocol {scheme!r} ({', '.join(SCHEMES)})")
    if not 1 <= int(match.group("port")) <= 65535:
        raise ClusterError(f"--cluster {excerpt(address)}: the port must be in 1..65535")
    return address


@dataclass(frozen=True)
class ClusterSecurity:
    """TLS files of a cluster (absolute paths), from a --cluster-security file."""

    source: str
    ca_file: str
    client_cert: str
    client_key: str
    scheduler_cert: str
    scheduler_key: str
    worker_cert: str
    worker_key: str

    def client(self) -> Any:
        """distributed.Security for a client (encryption required)."""
        from distributed import Security

        return Security(
            require_encryption=True,
            tls_ca_file=self.ca_file,
            tls_client_cert=self.client_cert,
            tls_client_key=self.client_key,
        )

    def local_cluster(self) -> Any:
        """distributed.Security for a LocalCluster's scheduler and workers started here."""
        from distributed import Security

        return Security(
            require_encryption=True,
            tls_ca_file=self.ca_file,
            tls_client_cert=self.client_cert,
            tls_client_key=self.client_key,
            tls_scheduler_cert=self.scheduler_cert,
            tls_scheduler_key=self.scheduler_key,
            tls_worker_cert=self.worker_cert,
            tls_worker_key=self.worker_key,
        )


def load_security(path: str | Path) -> ClusterSecurity:
    """Read and check a --cluster-security file: every file it names must be readable."""
    p = Path(path)
    data = parse_yaml(read_user_file(p, "cluster security file", ClusterError), str(p), ClusterError)
    top = Value(data, source=str(p), error=ClusterError).mapping(
        allowed=_KEYS, required=("tls_ca_file", "tls_client_cert")
    )

    def file(key: str, default: str | None = None) -> str:
        if key not in top and default is not None:
            return default
        name = top[key].string(nonempty=True)
        f = (p.parent / name).resolve()
        read_user_file(f, f"TLS file ({key} of {p})", ClusterError)  # readable, a regular file
        return str(f)

    client_cert = file("tls_client_cert")
    client_key = file("tls_client_key", client_cert)
    scheduler_cert = file("tls_scheduler_cert", client_cert)
    worker_cert = file("tls_worker_cert", client_cert)
    return ClusterSecurity(
        source=str(p),
        ca_file=file("tls_ca_file"),
        client_cert=client_cert,
        client_key=client_key,
        scheduler_cert=scheduler_cert,
        scheduler_key=file("tls_scheduler_key", client_key if scheduler_cert == client_cert else scheduler_cert),
        worker_cert=worker_cert,
        worker_key=file("tls_worker_key", client_key if worker_cert == client_cert else worker_cert),
    )
