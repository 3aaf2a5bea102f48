"""Ingest settings: defaults, precedence (flags > CPRIM_* > file), and one-line bad config."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from cprim.services.errors import ConfigError
from cprim.services.ingest.keys import DEFAULT_KEYS
from cprim.services.ingest.service import Ingest
from cprim.services.ingest.session import zenoh_config
from cprim.services.ingest.settings import load_settings

CPRIM = str(Path(sys.executable).parent / "cprim")


@pytest.fixture(autouse=True)
def _no_cprim_env(monkeypatch):
    for name in list(os.environ):
        if name.startswith("CPRIM_"):
            monkeypatch.delenv(name)


def test_defaults(tmp_path):
    settings = load_settings(data_dir=tmp_path)
    assert settings.mode == "peer"
    assert settings.listen == ["tcp/127.0.0.1:7447"]
    assert settings.connect == []
    assert tuple(settings.keys) == DEFAULT_KEYS
    assert settings.topic_types["ft_sensor/wrench"] == "geometry_msgs/msg/WrenchStamped"
    assert settings.flush_interval_s == 1.0
    assert settings.catalog_url == f"sqlite:///{tmp_path / 'catalog.sqlite'}"
    config = json.loads(str(zenoh_config(settings)))
    assert config["listen"]["endpoints"] == ["tcp/127.0.0.1:7447"]
    assert config["scouting"]["multicast"]["enabled"] is False


def test_flags_over_environment_over_file(tmp_path, monkeypatch):
    config = tmp_path / "ingest.toml"
    config.write_text(
        f'data_dir = "{tmp_path / "from-file"}"\nrotate_s = 60\nflush_interval_s = 0.25\n'
        '[topic_types]\n"arm/joint_states" = "sensor_msgs/msg/JointState"\n'
    )
    monkeypatch.setenv("CPRIM_ROTATE_S", "30")
    monkeypatch.setenv("CPRIM_KEYS", '["*/**/arm/joint_states/**"]')
    monkeypatch.setenv("CPRIM_DATABASE_URL", "sqlite:///elsewhere.sqlite")
    settings = load_settings(config, rotate_s=None, data_dir=tmp_path / "from-flag")
    assert settings.data_dir == tmp_path / "from-flag"
    assert settings.rotate_s == 30
    assert settings.flush_interval_s == 0.25
    assert settings.keys == ["*/**/arm/joint_states/**"]
    assert settings.topic_types["arm/joint_states"] == "sensor_msgs/msg/JointState"
    assert settings.topic_types["tcp_pose"] == "geometry_msgs/msg/PoseStamped"  # merged
    assert settings.catalog_url == "sqlite:///elsewhere.sqlite"


def test_json_file_with_an_ingest_table(tmp_path):
    config = tmp_path / "cprim.json"
    config.write_text(json.dumps({"ingest": {"data_dir": str(tmp_path), "compression": "lz4"}}))
    settings = load_settings(config)
    assert settings.compression == "lz4"
    assert settings.data_dir == tmp_path  # read from the table, not the default
    assert settings.flush_interval_s == 1.0  # what the file does not name keeps its default


@pytest.mark.parametrize(
    ("overrides", "file_text", "needle"),
    [
        ({}, None, "data_dir"),
        ({"listen": ["127.0.0.1:7447"]}, None, "not a Zenoh endpoint"),
        ({"keys": ["a/**/**/b?"]}, None, "not a key expression"),
        ({"keys": []}, None, "at least one key"),
        ({"topic_types": {"x": "not a type"}}, None, "not a ROS 2 message type"),
        ({"flush_interval_s": 0}, None, "flush_interval_s"),
        ({"compression": "gzip"}, None, "compression"),
        ({"colour": "red"}, None, "colour"),
        ({}, "data_dir = [", "--config"),
        ({}, "[1, 2]", "expected a table"),
    ],
)
def test_bad_settings_are_one_config_error_line(tmp_path, overrides, file_text, needle):
    config = None
    if file_text is not None:
        config = tmp_path / ("bad.toml" if file_text.startswith("data") else "bad.json")
        config.write_text(file_text)
    elif "data_dir" not in overrides and needle != "data_dir":
        overrides = {"data_dir": tmp_path, **overrides}
    with pytest.raises(ConfigError) as info:
        load_settings(config, **overrides)
    assert needle in str(info.value)
    assert "\n" not in str(info.value)


def test_relative_data_dir_becomes_absolute(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_settings(data_dir="data").data_dir == tmp_path / "data"


def test_a_configured_type_nobody_knows_fails_at_start(tmp_path):
    settings = load_settings(data_dir=tmp_path, listen=[], topic_types={"x": "foo_msgs/msg/Bar"})
    with pytest.raises(ConfigError, match="unknown type foo_msgs/msg/Bar"):
        Ingest(settings).start()


def cprim_ingest(*args):
    return subprocess.run(
        [CPRIM, "ingest", *map(str, args)], capture_output=True, text=True, timeout=60, check=False
    )


def test_cprim_ingest_bad_config_is_one_line_and_exit_2(tmp_path):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        cases = [
            (("--data-dir", tmp_path, "--listen", "nonsense"), "not a Zenoh endpoint"),
            (
                ("--data-dir", tmp_path, "--listen", f"tcp/127.0.0.1:{port}"),
                "Address already in use",
            ),
            (("--listen", "tcp/127.0.0.1:0"), "data_dir"),
            (("--data-dir", tmp_path, "--config", tmp_path / "missing.toml"), "cannot read"),
        ]
        for args, needle in cases:
            result = cprim_ingest(*args)
            assert result.returncode == 2, result.stderr
            lines = result.stderr.strip().splitlines()
            assert len(lines) == 1, result.stderr
            assert lines[0].startswith("cprim: error: ")
            assert needle in lines[0]
