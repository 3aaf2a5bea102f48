"""The names a job's figures give its demonstrations: robot and label, never an id.

A real SQLite catalog with two robots' logs and their stored segments.
"""

from cprim.services.registry.catalog import Catalog
from cprim.services.registry.database import Database
from cprim.services.registry.migrate import upgrade
from cprim.services.registry.segments import store_segments
from cprim.services.worker.inputs import demonstration_labels


def test_labels_name_the_robot_and_the_segment_label_numbered(tmp_path):
    url = f"sqlite:///{tmp_path / 'catalog.sqlite'}"
    database = Database(url)
    upgrade(database)
    catalog = Catalog(url, create=False)
    try:
        first = catalog.register(robot="robot_7", path=tmp_path / "a.mcap", status="closed")
        second = catalog.register(robot="robot_8", path=tmp_path / "b.mcap", status="closed")
        one, two = store_segments(
            database,
            first.id,
            [(0, 10, "funnel", "teach_events"), (20, 30, "funnel", "teach_events")],
        )
        (auto,) = store_segments(database, second.id, [(0, 10, "contact", "end_of_recording")])
        request = {
            "demonstrations": [
                {"log_id": first.id, "segment_id": one.id, "start_ns": 0, "end_ns": 10},
                {"log_id": first.id, "segment_id": two.id, "start_ns": 20, "end_ns": 30},
                {"log_id": second.id, "segment_id": auto.id, "start_ns": 0, "end_ns": 10},
                {"log_id": second.id, "segment_id": None, "start_ns": None, "end_ns": None},
                {"log_id": first.id, "segment_id": None, "start_ns": 5, "end_ns": 25},
                {"log_id": first.id, "segment_id": "gone", "start_ns": 0, "end_ns": 10},
            ]
        }
        assert demonstration_labels(catalog, database, request) == [
            "robot_7 · funnel 1",
            "robot_7 · funnel 2",
            "robot_8 · contact 1",
            "robot_8 · demo 1",
            "robot_7 · demo 1",
            "robot_7 · demo 2",  # a segment no longer stored: named as its span
        ]
    finally:
        catalog.close()
        database.close()
