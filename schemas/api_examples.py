"""Examples of the REST API's bodies (:mod:`schemas.api`), as a live server answered them.

Taken from a ``cprim serve`` that was sent two funnel demonstrations recorded by
``robot_7`` (epoch stamps, 100 Hz) and learned them; floats of the record rounded. They are
the ``examples`` of the models' JSON schemas, so ``/openapi.json``, ``/docs`` and
``/redoc`` show them; ``tests/services/api/test_api_openapi.py`` validates each against
its model, so they cannot drift from the bodies.
"""

from __future__ import annotations

from typing import Any

LOG_ID = "78d9b4dc-a4d6-49f2-90a8-99b568391243"
OTHER_LOG_ID = "8453c415-fc45-437f-add4-4bd18e37a29f"
SEGMENT_ID = "046e9bd9-ccfd-4c98-a73b-d60c331107d7"
JOB_ID = "90571032-3ca6-49c9-81da-a6ed4a1b229a"
#: The first log's first and last stamps (2026-03-14T09:26:53Z + 5.08 s), nanoseconds.
START_NS = 1_773_480_413_000_000_000
END_NS = 1_773_480_418_080_000_000
OTHER_START_NS = 1_773_480_473_000_000_000
OTHER_END_NS = 1_773_480_478_090_000_000
_TOPICS = {
    "/robot_7/tcp_pose": "geometry_msgs/msg/PoseStamped",
    "/robot_7/ft_sensor/wrench": "geometry_msgs/msg/WrenchStamped",
}


def _log_links(log_id: str) -> dict[str, str]:
    return {"self": f"/logs/{log_id}", "segments": f"/logs/{log_id}/segments"}


LOG: dict[str, Any] = {
    "id": LOG_ID,
    "robot": "robot_7",
    "status": "closed",
    "created_at": "2026-03-14T09:41:28.737482Z",
    "start_ns": START_NS,
    "end_ns": END_NS,
    "topics": _TOPICS,
    "message_counts": {"/robot_7/tcp_pose": 509, "/robot_7/ft_sensor/wrench": 509},
    "sha256": "da9a19bc8a58855228a608bbf62e5c5dc1bef1fe31d52917606b62814f48ae1b",
    "size_bytes": 52146,
    "links": _log_links(LOG_ID),
}
OTHER_LOG: dict[str, Any] = {
    **LOG,
    "id": OTHER_LOG_ID,
    "created_at": "2026-03-14T09:41:28.780084Z",
    "start_ns": OTHER_START_NS,
    "end_ns": OTHER_END_NS,
    "message_counts": {"/robot_7/tcp_pose": 510, "/robot_7/ft_sensor/wrench": 510},
    "sha256": "e4947cea1781f956b0f5df29b6a17dcbb58bb25bba53b9663684d736dea40c9b",
    "size_bytes": 52254,
    "links": _log_links(OTHER_LOG_ID),
}
SEGMENT: dict[str, Any] = {
    "id": SEGMENT_ID,
    "log_id": LOG_ID,
    "ordinal": 0,
    "start_ns": START_NS,
    "end_ns": END_NS,
    "duration_s": 5.08,
    "label": "contact",
    "reason": "end_of_recording",
}

_DEMONSTRATIONS = [
    {"log_id": LOG_ID, "segment_id": None, "start_ns": None, "end_ns": None},
    {"log_id": OTHER_LOG_ID, "segment_id": None, "start_ns": None, "end_ns": None},
]
#: ``POST /primitives``: whole logs, a stored segment, a span of a log (epoch ns).
LEARN_FROM_LOGS: dict[str, Any] = {
    "name": "funnel",
    "demonstrations": [{"log_id": LOG_ID}, {"log_id": OTHER_LOG_ID}],
}
LEARN_FROM_SEGMENT: dict[str, Any] = {
    "name": "funnel",
    "demonstrations": [{"segment_id": SEGMENT_ID}],
    "params": {"alpha_deg": 20.0, "window_s": 0.2},
}
LEARN_FROM_SPAN: dict[str, Any] = {
    "name": "funnel",
    "demonstrations": [{"log_id": LOG_ID, "start_ns": START_NS + 500_000_000, "end_ns": END_NS}],
}
JOB_QUEUED: dict[str, Any] = {
    "id": "e1a77bef-7de4-4468-9aa3-1e4ec6a7106c",
    "name": "funnel",
    "state": "queued",
    "attempts": 0,
    "created_at": "2026-03-14T09:41:28.833684Z",
    "started_at": None,
    "finished_at": None,
    "error": None,
    "version": None,
    "demonstrations": _DEMONSTRATIONS,
    "links": {"self": "/jobs/e1a77bef-7de4-4468-9aa3-1e4ec6a7106c"},
}
JOB_DONE: dict[str, Any] = {
    **JOB_QUEUED,
    "id": JOB_ID,
    "state": "done",
    "attempts": 1,
    "started_at": "2026-03-14T09:41:32.173940Z",
    "finished_at": "2026-03-14T09:41:33.180438Z",
    "version": 1,
    "links": {"self": f"/jobs/{JOB_ID}", "version": "/primitives/funnel/versions/1"},
}
_PARAMS: dict[str, Any] = {
    "alpha_deg": 20.0,
    "sigma_rad2": 0.03,
    "window_s": 0.2,
    "grid_deg": 1.0,
    "contact_force_n": 2.0,
    "min_displacement_m": 0.001,
    "max_window_s": 1.0,
    "polygon": "arcs",
    "edge_samples": 8,
    "ring_points": 32,
    "parallel_deg": 1.0,
    "min_inlier_fraction": 0.5,
    "stability_windows_s": [0.1, 0.2, 0.5, 1.0],
}
VERSION: dict[str, Any] = {
    "number": 1,
    "created_at": "2026-03-14T09:41:33.179850Z",
    "job_id": JOB_ID,
    "etag": '"c2d20e11ecf2046366a3507e2579c026"',
    "n_compliant_axes": 2,
    "schema_version": "1",
    "aliases": ["latest", "production"],
    "sources": [{**d, "source": f"log:{d['log_id']}"} for d in _DEMONSTRATIONS],
    "params": _PARAMS,
    "package_version": "0.1.0",
    "runs": 1,
    "successes": 1,
    "last_run_at": "2026-03-14T09:43:02.657863Z",
    "links": {
        "self": "/primitives/funnel/versions/1",
        "executions": "/primitives/funnel/versions/1/executions",
        "figure": "/primitives/funnel/versions/1/figure.png",
    },
}
PRIMITIVE: dict[str, Any] = {
    "name": "funnel",
    "created_at": "2026-03-14T09:41:33.180960Z",
    "latest": 1,
    "aliases": {"latest": 1, "production": 1},
    "versions": [VERSION],
}
PRIMITIVE_SUMMARY: dict[str, Any] = {
    "name": "funnel",
    "created_at": "2026-03-14T09:41:33.180960Z",
    "updated_at": "2026-03-14T09:41:33.179850Z",
    "latest": 1,
    "n_versions": 1,
    "links": {"self": "/primitives/funnel", "latest": "/primitives/funnel@latest"},
}
ALIAS: dict[str, Any] = {"name": "funnel", "alias": "production", "version": 1}
EXECUTION_REPORT: dict[str, Any] = {
    "success": True,
    "final_position_m": [0.412, -0.031, 0.118],
    "final_orientation_xyzw": [0.0, 0.0, 0.0, 1.0],
    "peak_force_n": 14.2,
    "duration_s": 6.8,
    "stop_reason": "goal",
    "robot": "robot_7",
}
EXECUTION: dict[str, Any] = {
    **EXECUTION_REPORT,
    "id": "ea903b5e-9da7-4d8e-9057-93af45bbba90",
    "name": "funnel",
    "version": 1,
    "reported_at": "2026-03-14T09:43:02.657863Z",
}
TOKEN_REQUEST: dict[str, Any] = {
    "scopes": ["primitives:read"],
    "label": "robot_7 executor",
    "robot": "robot_7",
}
TOKEN_MADE: dict[str, Any] = {
    "id": "7206c905df5f",
    "scopes": ["primitives:read"],
    "label": "robot_7 executor",
    "created_at": "2026-03-14T09:43:00.666537Z",
    "revoked_at": None,
    "robot": "robot_7",
    "token": "cprim_3vQk0n1m2Xb7Y9sTqLw8ZcR4uH6jP5eA0dF2gK1iJ7o",
}
TOKEN_ADMIN: dict[str, Any] = {
    "id": "2e281c93298f",
    "scopes": ["admin"],
    "label": "CPRIM_ADMIN_TOKEN",
    "created_at": "2026-03-14T09:40:28.109206Z",
    "revoked_at": None,
    "robot": None,
    "token": None,
}
ERROR_NOT_FOUND: dict[str, Any] = {
    "error": {"code": "not_found", "message": f"no log {LOG_ID[:8]!r}", "field": "log_id"}
}
ERROR_INVALID: dict[str, Any] = {
    "error": {
        "code": "span_out_of_range",
        "message": f"demonstrations[0].end_ns: 5080000000 is before the start of the log (log "
        f"{LOG_ID!r} holds [{START_NS}, {END_NS}] ns)",
        "field": "demonstrations[0].end_ns",
    }
}
HEALTH: dict[str, Any] = {"status": "ok"}
READY: dict[str, Any] = {
    "status": "ready",
    "database": "sqlite",
    "steps": {
        "migrate": "ok",
        "admin_token": "ok (created: token 2e281c93298f)",
        "worker": "ok (worker cell-pc:13099:dd59b9)",
    },
}

#: A version's body: the primitive record two funnel demonstrations gave (2 axes).
RECORD: dict[str, Any] = {
    "schema_version": "1",
    "frame_id": "base",
    "direction": [-0.002399, -0.000946, -0.999997],
    "compliant_axes": [[-0.722782, -0.691072, 0.002387], [-0.691072, 0.722785, 0.000974]],
    "execution": {
        "stiffness_n_m": 500.0,
        "compliant_stiffness_n_m": 0.0,
        "damping_ratio": 0.7,
        "speed_m_s": 0.0159,
        "travel_m": 0.0793,
        "travel_margin": 0.25,
        "contact_travel_margin": 1.0,
        "stall_speed_m_s": 0.003,
        "stall_time_s": 1.0,
        "force_limit_n": 20.0,
        "time_limit_s": 18.6928,
    },
    "evidence": {
        "n_demonstrations": 2,
        "n_windows": 50,
        "n_inliers": 50,
        "projection_center": [-0.409097, -0.406811, -0.816789],
        "projection_from_base": [
            [0.907881, -0.091604, -0.409097],
            [0.091604, -0.908908, 0.406811],
            [-0.409097, -0.406811, -0.816789],
        ],
        "feasible_region_rad": [
            [0.7998, 0.0079],
            [0.3083, -0.0213],
            [-0.0131, -0.7617],
            [0.096, -0.8136],
            [0.4341, -0.8433],
            [0.7787, -0.8145],
            [0.8163, -0.7853],
            [0.844, -0.6066],
            [0.8515, -0.4585],
            [0.8424, -0.2433],
        ],
        "chebyshev_center_rad": [0.4313, -0.4284],
        "direction_rad": [0.4336, -0.4327],
        "margin_rad": 0.4145,
        "bic": [12.6294, 11.0111, 8.7512],
        "bic_parameters": [0, 2, 3],
        "log_likelihood": [-6.3147, -4.8124, -3.3359],
        "demonstrations": [
            {
                "source": f"log:{LOG_ID}",
                "n_windows": 25,
                "n_dropped": 0,
                "n_free_space": 0,
                "n_inliers": 25,
                "mean_direction": [-0.707581, 0.002841, -0.706627],
                "phi_rad": [-0.7837, -0.0039],
                "contact_deflection_rad": [-0.7835, 0.0027],
                "used_for_axes": True,
                "travel_m": 0.0793,
                "used_start_ns": START_NS,
                "used_end_ns": END_NS,
                "cut": [],
                "n_positive_work": 0,
            },
            {
                "source": f"log:{OTHER_LOG_ID}",
                "n_windows": 25,
                "n_dropped": 0,
                "n_free_space": 0,
                "n_inliers": 25,
                "mean_direction": [-0.000549, -0.707014, -0.707199],
                "phi_rad": [0.0013, 0.7843],
                "contact_deflection_rad": [-0.0017, 0.7843],
                "used_for_axes": True,
                "travel_m": 0.0793,
                "used_start_ns": OTHER_START_NS,
                "used_end_ns": OTHER_END_NS,
                "cut": [],
                "n_positive_work": 0,
            },
        ],
        "warnings": [],
        "window_stability": {
            "runs": [
                {
                    "window_s": window_s,
                    "direction": direction,
                    "n_compliant_axes": 2,
                    "n_windows": n_windows,
                    "error": None,
                }
                for window_s, direction, n_windows in (
                    (0.1, [-0.004498, -0.000889, -0.999989], 100),
                    (0.2, [-0.002399, -0.000946, -0.999997], 50),
                    (0.5, [2.9e-05, 0.002429, -0.999997], 20),
                    (1.0, [-0.001008, 0.001155, -0.999999], 10),
                )
            ],
            "max_angle_deg": 0.3216,
            "axis_counts_agree": True,
            "stable": True,
        },
    },
    "provenance": {
        "sources": [
            {"source": f"log:{LOG_ID}", "start_ns": START_NS, "end_ns": END_NS},
            {"source": f"log:{OTHER_LOG_ID}", "start_ns": OTHER_START_NS, "end_ns": OTHER_END_NS},
        ],
        "params": _PARAMS,
        "package_version": "0.1.0",
    },
}

#: ``POST /primitives`` of peg demonstrations with orientation and torque (version 2): the
#: centre of compliance at the tip of a 60 mm peg, the contact torque of 2 N at its 5 mm
#: radius.
LEARN_6D: dict[str, Any] = {
    "name": "peg",
    "demonstrations": [{"log_id": LOG_ID}, {"log_id": OTHER_LOG_ID}],
    "reference_point_m": [0.0, 0.0, -0.06],
    "rotation_params": {"contact_torque_nm": 0.01, "torque_residual_nm": 0.005},
}
#: A version-2 body: the translation as :data:`RECORD`, and a square peg's turn about the
#: hole's axis to find its yaw, compliant in tilt about its tip (the rotational evidence
#: left out).
RECORD_V2: dict[str, Any] = {
    **RECORD,
    "schema_version": "2",
    "rotation": {
        "reference_point_m": [0.0, 0.0, -0.06],
        "direction": [0.0, 0.0, 1.0],
        "compliant_axes": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
        "execution": {
            "stiffness_nm_rad": 10.0,
            "compliant_stiffness_nm_rad": 0.0,
            "damping_nms_rad": 0.2,
            "speed_rad_s": 0.1,
            "travel_rad": 0.35,
            "torque_limit_nm": 1.0,
        },
    },
}
