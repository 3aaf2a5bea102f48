"""A client generated from the served ``/openapi.json`` type-checks and parses real bodies.

datamodel-code-generator (a real generator, from PyPI) makes pydantic models of every
schema and of each path's inline response (the ``oneOf`` of ``GET /primitives/{ref}``) from
the document a live server serves; ``mypy --strict`` checks them together with a module
that uses them as a client would; then the models parse the same server's real bodies: a
log list, a log's segments, a queued and a finished job, the learned record (the 201 of
``POST /primitives?wait=``, by number and by alias) and the primitive, and an error.
"""

import importlib.util
import json
import re
import subprocess
import sys

import httpx
import pytest
from api_helpers import ADMIN, unique, upload

GENERATOR = [
    sys.executable,
    "-m",
    "datamodel_code_generator",
    "--input-file-type",
    "openapi",
    "--openapi-scopes",
    "schemas",
    "paths",
    "--output-model-type",
    "pydantic_v2.BaseModel",
    "--target-python-version",
    "3.11",
    "--use-standard-collections",
    "--use-union-operator",
    "--field-constraints",
    "--deserialize-default-values",
    "enum",
    "--formatters",
    "builtin",
    "--use-operation-id-as-name",  # GetByRefResponse: the operation ids are the routes' names
]
#: datamodel-code-generator 0.114 writes the JSON default of a tuple field (the tool model's
#: ``gravity_base_m_s2``, ``[0.0, 0.0, -9.81]``) as a list literal, which mypy rejects. That
#: one error of the generator's is allowed, once per such field of the document; no other.
GENERATOR_TUPLE_DEFAULT = re.compile(
    r'error: Incompatible types in assignment \(expression has type "list\[float\]", '
    r'variable has type "tuple\[float(, float)*\]( \| None)?"\)  \[assignment\]$'
)
#: Code a client would write against the generated models; mypy checks it with them.
USAGE = """\
from models import (
    ErrorBody,
    GetByRefResponse,
    JobView,
    LogList,
    PrimitiveRecord,
    PrimitiveView,
    SegmentList,
)


def log_ids(body: LogList) -> list[str]:
    return [log.id for log in body.logs]


def spans_ns(body: SegmentList) -> list[tuple[int, int]]:
    return [(segment.start_ns, segment.end_ns) for segment in body.segments]


def direction(record: PrimitiveRecord) -> tuple[float, float, float]:
    return record.direction


def made_version(job: JobView) -> int | None:
    return job.version


def record_by_alias(body: GetByRefResponse) -> PrimitiveRecord:
    if not isinstance(body.root, PrimitiveRecord):
        raise TypeError("name@alias answers a record")
    return body.root


def primitive_by_name(body: GetByRefResponse) -> PrimitiveView:
    if not isinstance(body.root, PrimitiveView):
        raise TypeError("a bare name answers the primitive")
    return body.root


def blamed(body: ErrorBody) -> str | None:
    return body.error.field
"""


def tuple_fields_with_defaults(document) -> int:
    found = 0
    for component in document["components"]["schemas"].values():
        for prop in component.get("properties", {}).values():
            found += "prefixItems" in prop and "default" in prop
    return found


@pytest.fixture(scope="module")
def generated(sqlite_server, tmp_path_factory):
    """The generated models' module (imported), and the document they came from."""
    folder = tmp_path_factory.mktemp("generated")
    document = httpx.get(sqlite_server.url + "/openapi.json", timeout=60.0).json()
    (folder / "openapi.json").write_text(json.dumps(document), encoding="utf-8")
    output = folder / "models.py"
    run = subprocess.run(
        [*GENERATOR, "--input", str(folder / "openapi.json"), "--output", str(output)],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert run.returncode == 0, run.stderr
    assert "warning" not in run.stderr.lower(), run.stderr
    (folder / "usage.py").write_text(USAGE, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("generated_models", output)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # pydantic resolves the generated generics through it
    try:
        spec.loader.exec_module(module)
        yield {"folder": folder, "models": module, "document": document}
    finally:
        del sys.modules[spec.name]


def test_generated_client_type_checks(generated):
    folder = generated["folder"]
    (folder / "mypy.ini").write_text("[mypy]\nstrict = True\nplugins = pydantic.mypy\n")
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "mypy",
            "--config-file",
            "mypy.ini",
            "--cache-dir",
            str(folder / ".mypy_cache"),
            "models.py",
            "usage.py",
        ],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    errors = [line for line in run.stdout.splitlines() if ": error: " in line]
    known = [line for line in errors if GENERATOR_TUPLE_DEFAULT.search(line)]
    assert [line for line in errors if line not in known] == [], run.stdout
    assert all(line.startswith("models.py:") for line in known)
    assert len(known) <= tuple_fields_with_defaults(generated["document"])
    assert "usage.py" not in run.stdout


def test_generated_models_parse_real_bodies(sqlite_server, mcap_files, generated):
    models = generated["models"]
    with httpx.Client(base_url=sqlite_server.url, headers=ADMIN, timeout=120.0) as client:
        ids = [upload(client, mcap_files[name]) for name in ("funnel-0", "funnel-90")]
        logs = models.LogList.model_validate(client.get("/logs").json())
        assert set(ids) <= {log.id for log in logs.logs}
        segments = models.SegmentList.model_validate(client.get(f"/logs/{ids[0]}/segments").json())
        assert segments.log_id == ids[0]
        assert all(s.end_ns > s.start_ns for s in segments.segments)

        name = unique("generated")
        demonstrations = [{"log_id": log_id} for log_id in ids]
        queued = client.post("/primitives", json={"name": name, "demonstrations": demonstrations})
        assert queued.status_code == 202, queued.text
        assert models.JobView.model_validate(queued.json()).name == name
        learned = client.post(
            "/primitives",
            params={"wait": 120},
            json={"name": name, "demonstrations": demonstrations},
        )
        assert learned.status_code == 201, learned.text
        record = models.PrimitiveRecord.model_validate(learned.json())
        assert record.direction[2] < -0.99  # the funnel's axis: straight down
        assert len(record.compliant_axes) == 2

        job = models.JobView.model_validate(
            client.get(f"/jobs/{learned.headers['cprim-job']}").json()
        )
        assert job.state == "done"
        assert job.version == int(learned.headers["cprim-version"])
        number = job.version
        by_number = client.get(f"/primitives/{name}/versions/{number}").json()
        assert models.PrimitiveRecord.model_validate(by_number) == record
        by_alias = models.GetByRefResponse.model_validate(
            client.get(f"/primitives/{name}@latest").json()
        )
        assert isinstance(by_alias.root, models.PrimitiveRecord)
        assert by_alias.root == record
        by_name = models.GetByRefResponse.model_validate(client.get(f"/primitives/{name}").json())
        assert isinstance(by_name.root, models.PrimitiveView)
        numbers = [v.number for v in by_name.root.versions]
        assert number in numbers
        assert by_name.root.latest == max(numbers)

        missing = client.get(f"/logs/{unique('none')}")
        assert missing.status_code == 404
        assert models.ErrorBody.model_validate(missing.json()).error.field == "log_id"
