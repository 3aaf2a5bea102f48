"""The demo's stack on loopback takes nothing of a fleet's settings from the user's shell."""

import os
import secrets

import psutil

from cprim.services.demo.stack import Stack


def test_children_get_no_cprim_variable_of_the_shell(tmp_path, monkeypatch):
    # A shell set up for a fleet: with these the ingest would not start on loopback (a user
    # without a password is refused; the router is elsewhere).
    monkeypatch.setenv("CPRIM_ZENOH_USER", "fleet-executor")
    monkeypatch.setenv("CPRIM_ZENOH_TLS_ROOT_CA", str(tmp_path / "fleet-ca.pem"))
    monkeypatch.setenv("CPRIM_CONNECT", '["tcp/192.0.2.1:7447"]')
    monkeypatch.setenv("CPRIM_DATABASE_URL", "postgresql://fleet@192.0.2.2/fleet")
    token = secrets.token_urlsafe(16)
    with Stack(tmp_path, token) as stack:
        stack.start_ingest()
        assert "recording" in stack.output("ingest")
        (ingest,) = [
            child
            for child in psutil.Process().children()
            if str(stack.data_dir) in " ".join(child.cmdline())
        ]
        environ = ingest.environ()
    assert sorted(name for name in environ if name.startswith("CPRIM_")) == ["CPRIM_ADMIN_TOKEN"]
    assert environ["CPRIM_ADMIN_TOKEN"] == token
    assert environ["PATH"] == os.environ["PATH"]  # the rest of the environment is inherited
