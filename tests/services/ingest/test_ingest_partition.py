"""Partitioning a fleet by key expression, as docker-compose.yml does with two ingests."""


def test_an_ingest_records_only_the_robots_its_keys_select(tools, tmp_path, endpoint):
    data_dir = tmp_path / "data"
    keys = ("*/robot_a$*/ft_sensor/wrench/**", "*/robot_a$*/tcp_pose/**")
    args = ["--data-dir", str(data_dir), "--listen", endpoint]
    for key in keys:
        args += ["--key", key]
    ingest = tools.ingest(*args)
    ingest.wait_ready()
    out = tmp_path / "published.jsonl"
    publisher = tools.publish(
        {
            "connect": endpoint,
            "robots": ["robot_a1", "robot_b1"],
            "count": 50,
            "out": str(out),
            # Only these streams are selected: the others have no subscriber to wait for.
            "wait_subscribers": ["robot_a1/ft_sensor/wrench", "robot_a1/tcp_pose"],
        }
    )
    ingest.wait_recorded({"robot_a1": 100})
    assert ingest.stop() == 0, ingest.text()
    publisher.finish()
    sent = tools.published(out)
    assert {m["key"].split("/")[1] for m in sent} == {"robot_a1", "robot_b1"}
    assert sorted(p.name for p in data_dir.iterdir() if p.is_dir()) == ["robot_a1"]
    recorded = [t for path in data_dir.glob("robot_a1/*.mcap") for t in tools.read_mcap(path)]
    # Wrench and pose of robot_a1 only: not its teach events, which no key selects.
    from_a = [m for m in sent if m["key"].split("/")[1] == "robot_a1" and "/teach/" not in m["key"]]
    assert len(recorded) == len(from_a) == 100
