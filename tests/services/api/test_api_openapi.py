"""The served ``/openapi.json`` says what every route answers, with examples that are valid.

Read from a live server (SQLite): every operation has a 2xx response with a real schema
(not ``{}``), every error status the one error body, every ``get`` a ``head`` beside it,
the operation ids are unique, and every example (of the models and of the media types)
validates against the model it illustrates.
"""

import httpx
import pytest
from pydantic import BaseModel, TypeAdapter

import cprim.schemas.api
from cprim.schemas import PrimitiveRecord
from cprim.schemas.api import ErrorBody, PrimitiveOrRecord, PrimitiveView
from cprim.schemas.api_examples import RECORD, RECORD_V2
from cprim.schemas.primitive_v2 import PrimitiveRecordV2, RecordBody

REF = "#/components/schemas/"
METHODS = ("get", "head", "post", "put", "delete", "patch")
#: The models of the API's bodies, by component name.
MODELS: dict[str, type[BaseModel]] = {
    name: model
    for name, model in vars(cprim.schemas.api).items()
    if isinstance(model, type)
    and issubclass(model, BaseModel)
    and model.__module__ == "cprim.schemas.api"
} | {"PrimitiveRecord": PrimitiveRecord, "PrimitiveRecordV2": PrimitiveRecordV2}
#: A version's body, either version (OpenAPI ``oneOf``).
RECORDS = {"oneOf": [{"$ref": REF + "PrimitiveRecord"}, {"$ref": REF + "PrimitiveRecordV2"}]}


@pytest.fixture(scope="module")
def document(sqlite_server):
    answer = httpx.get(sqlite_server.url + "/openapi.json", timeout=60.0)
    assert answer.status_code == 200
    return answer.json()


def operations(document):
    for path, item in document["paths"].items():
        for method in METHODS:
            if method in item:
                yield method, path, item[method]


def media_schemas(response):
    return [media.get("schema", {}) for media in response.get("content", {}).values()]


def test_every_operation_has_a_2xx_response_with_a_schema(document):
    checked = 0
    for method, path, operation in operations(document):
        successes = {code: r for code, r in operation["responses"].items() if code.startswith("2")}
        assert successes, f"{method} {path} declares no 2xx response"
        for code, response in successes.items():
            schemas_ = media_schemas(response)
            if method == "head":
                assert schemas_ == [], f"HEAD {path} {code} declares a body"
            elif code == "204":
                assert schemas_ == [], f"{method} {path} 204 declares a body"
            else:
                assert schemas_, f"{method} {path} {code} declares no content"
                assert all(schema not in ({}, None) for schema in schemas_), (method, path, code)
                checked += 1
    assert checked >= 20


def test_every_error_status_is_the_error_body(document):
    error_ref = {"$ref": REF + "ErrorBody"}
    seen = set()
    for method, path, operation in operations(document):
        for code, response in operation["responses"].items():
            if not code.startswith(("4", "5")):
                continue
            seen.add(code)
            if method == "head":
                assert "content" not in response, (method, path, code)
            else:
                assert media_schemas(response) == [error_ref], (method, path, code)
    assert {"400", "401", "403", "404", "409", "413", "415", "422", "503", "507"} <= seen
    assert "HTTPValidationError" not in document["components"]["schemas"]


def test_authenticated_operations_declare_401_and_403(document):
    for method, path, operation in operations(document):
        if operation.get("security"):
            assert {"401", "403"} <= set(operation["responses"]), (method, path)
    public = {path for _, path, operation in operations(document) if "security" not in operation}
    assert public == {"/healthz", "/readyz", "/metrics"}


def test_head_beside_every_get_and_unique_operation_ids(document):
    ids = [operation["operationId"] for _, _, operation in operations(document)]
    assert len(ids) == len(set(ids))
    for path, item in document["paths"].items():
        if "get" in item:
            head = item["head"]
            assert head["operationId"] == item["get"]["operationId"] + "_head"
            assert head.get("parameters") == item["get"].get("parameters")
            assert head.get("security") == item["get"].get("security")
            assert set(head["responses"]) == set(item["get"]["responses"]), path


def test_the_primitive_routes_say_the_truth(document):
    paths = document["paths"]
    version = paths["/primitives/{name}/versions/{number}"]["get"]["responses"]["200"]
    (served,) = media_schemas(version)
    assert served["oneOf"] == RECORDS["oneOf"]  # a version's body is of its own version
    assert {"ETag", "Cprim-Version", "Content-Location"} <= set(version["headers"])
    learned = paths["/primitives"]["post"]["responses"]
    (created,) = media_schemas(learned["201"])
    assert created["oneOf"] == RECORDS["oneOf"]
    assert media_schemas(learned["202"]) == [{"$ref": REF + "JobView"}]
    (by_ref,) = media_schemas(paths["/primitives/{ref}"]["get"]["responses"]["200"])
    assert by_ref["oneOf"] == [
        {"$ref": REF + "PrimitiveView"},
        {"$ref": REF + "PrimitiveRecord"},
        {"$ref": REF + "PrimitiveRecordV2"},
    ]
    # The two records forbid each other: a v1 record has no rotation, a v2 one is "2".
    records = document["components"]["schemas"]
    assert records["PrimitiveRecord"]["additionalProperties"] is False
    assert "rotation" not in records["PrimitiveRecord"]["properties"]
    assert records["PrimitiveRecordV2"]["properties"]["schema_version"]["const"] == "2"
    figure = paths["/primitives/{name}/versions/{number}/figure.png"]["get"]["responses"]["200"]
    assert figure["content"]["image/png"]["schema"]["format"] == "binary"
    metrics = paths["/metrics"]["get"]["responses"]["200"]
    assert list(metrics["content"]) == ["text/plain"]


def test_the_union_tells_a_record_from_a_primitive():
    union = TypeAdapter(PrimitiveOrRecord)
    assert isinstance(union.validate_python(RECORD), PrimitiveRecord)
    assert isinstance(union.validate_python(RECORD_V2), PrimitiveRecordV2)
    records = TypeAdapter(RecordBody)
    assert isinstance(records.validate_python(RECORD), PrimitiveRecord)
    assert isinstance(records.validate_python(RECORD_V2), PrimitiveRecordV2)
    with pytest.raises(ValueError, match="schema_version"):  # v1 refuses a later major
        records.validate_python({**RECORD, "schema_version": "3"})
    view = cprim.schemas.api.PrimitiveView.model_json_schema()["examples"][0]
    assert isinstance(union.validate_python(view), PrimitiveView)
    with pytest.raises(ValueError, match="frame_id"):  # a record's failure, not a view's
        union.validate_python({**RECORD, "frame_id": ""})


def test_every_model_example_validates():
    counted = 0
    for name, model in MODELS.items():
        examples = model.model_json_schema().get("examples", [])
        if name == "PrimitiveRecord":
            examples = [RECORD]
        if name == "PrimitiveRecordV2":
            examples = [RECORD_V2]
        for example in examples:
            model.model_validate(example)
            counted += 1
    assert counted >= 25
    assert {"ErrorBody", "LogList", "JobView", "PrimitiveRequest", "TokenView"} <= {
        name for name, model in MODELS.items() if model.model_json_schema().get("examples")
    }


def test_every_served_example_validates_against_its_model(document):
    """The document's examples: FastAPI drops their nulls; what is left must still be valid."""
    counted = 0
    components = document["components"]["schemas"]
    for name, component in components.items():
        for example in component.get("examples", []):
            MODELS[name].model_validate(example)
            counted += 1
    bodies = []
    for method, path, operation in operations(document):
        holders = [operation.get("requestBody", {}), *operation["responses"].values()]
        bodies.extend(
            (method, path, media) for h in holders for media in h.get("content", {}).values()
        )
    for _, _, media in bodies:
        ref = media.get("schema", {}).get("$ref", "")
        given = [media["example"]] if "example" in media else []
        given += [named["value"] for named in media.get("examples", {}).values()]
        if ref:
            for example in given:
                MODELS[ref.removeprefix(REF)].model_validate(example)
                counted += 1
        elif given:
            for example in given:
                TypeAdapter(PrimitiveOrRecord).validate_python(example)
                counted += 1
    assert counted >= 50
    error = document["components"]["schemas"]["ErrorBody"]["examples"][0]
    assert ErrorBody.model_validate(error).error.field == "log_id"
