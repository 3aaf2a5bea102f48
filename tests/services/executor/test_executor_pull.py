"""Pulling versions from a live `cprim serve`: ETags, the disk cache, offline use, refusals."""

import contextlib
import json
import re

import pytest
from executor_helpers import cprim, dead_url, error_line

from cprim.schemas import PrimitiveRecord
from cprim.services.client import NotFoundError
from cprim.services.errors import InvalidArgumentError
from cprim.services.executor.cache import PrimitiveCache
from cprim.services.executor.errors import ApiRefusedError, ApiUnreachableError, InvalidRecordError
from cprim.services.executor.pull import pull
from cprim.services.executor.refs import PrimitiveRef, parse_ref

BAD_TOKEN = "not-a-" + "token"


def test_references():
    assert parse_ref("funnel") == PrimitiveRef("funnel", alias="latest")
    assert parse_ref("funnel@production") == PrimitiveRef("funnel", alias="production")
    assert parse_ref("my.funnel-2/17") == PrimitiveRef("my.funnel-2", version=17)
    assert str(parse_ref("funnel/3")) == "funnel/3"
    assert parse_ref("funnel/3").url_path == "/primitives/funnel/versions/3"
    assert parse_ref("funnel").url_path == "/primitives/funnel@latest"
    for bad in ("Funnel", "funnel@", "funnel/0", "funnel/x", "funnel@a@b", "/3", "", "f/3/4"):
        with pytest.raises(InvalidArgumentError, match="expected NAME, NAME@ALIAS or NAME/"):
            parse_ref(bad)


def test_alias_is_pulled_then_revalidated_with_its_etag(api, funnel, cache_dir):
    first = pull(funnel, api.url, token=api.token, cache_dir=cache_dir)
    assert first.source == "pulled"
    assert not first.from_cache
    assert (first.name, first.version) == (funnel, 1)
    served = api.client.primitives.by_alias(funnel)
    assert first.etag == served.etag
    assert first.record == PrimitiveRecord.model_validate_json(served.body)
    entry = json.loads((cache_dir / funnel / "@latest.json").read_text())
    assert entry["etag"] == first.etag
    assert entry["version"] == 1
    assert (cache_dir / funnel / "1.json").is_file()  # also under its number

    again = pull(f"{funnel}@latest", api.url, token=api.token, cache_dir=cache_dir)
    assert again.source == "revalidated"  # the server answered 304 to If-None-Match
    assert again.from_cache
    assert again.etag == first.etag
    assert again.record == first.record
    log = api.server.output()
    assert re.search(rf'GET /primitives/{re.escape(funnel)}@latest HTTP/1.1" 304', log), log[-2000:]


def test_a_numbered_version_in_the_cache_is_used_without_a_request(api, funnel, cache_dir):
    pull(f"{funnel}/1", api.url, token=api.token, cache_dir=cache_dir)
    cached = pull(f"{funnel}/1", dead_url(), cache_dir=cache_dir, warn=pytest.fail)
    assert cached.source == "cached"
    assert cached.version == 1


def test_with_the_api_down_an_alias_runs_the_cached_copy_with_a_warning(api, funnel, cache_dir):
    pulled = pull(funnel, api.url, token=api.token, cache_dir=cache_dir)
    warnings = []
    url = dead_url()
    offline = pull(funnel, url, token=api.token, cache_dir=cache_dir, warn=warnings.append)
    assert offline.source == "offline"
    assert offline.record == pulled.record
    (warning,) = warnings
    assert f"cannot reach the API at {url}: connection refused" in warning
    assert f"cached copy of {funnel}@latest" in warning


def test_without_a_cached_copy_the_api_down_is_one_line(tmp_path, cache_dir):
    url = dead_url()
    with pytest.raises(ApiUnreachableError) as caught:
        pull("funnel@latest", url, cache_dir=cache_dir)
    assert str(caught.value) == (
        f"cannot reach the API at {url}: connection refused, and no cached copy of "
        f"funnel@latest in {cache_dir}"
    )
    result = cprim(
        tmp_path, "execute", "funnel", "--api", url, "--backend", "sim", "--scene", "funnel"
    )
    assert result.returncode == 2, result.stderr
    assert error_line(result) == f"cprim: error: {caught.value}"
    assert result.stdout == ""


def test_unknown_versions_and_aliases_are_refused_in_one_line(api, funnel, tmp_path, cache_dir):
    with pytest.raises(ApiRefusedError, match=f"primitive '{funnel}' has no version 9") as caught:
        pull(f"{funnel}/9", api.url, token=api.token, cache_dir=cache_dir)
    assert caught.value.status == 404
    with pytest.raises(ApiRefusedError, match=f"primitive '{funnel}' has no alias 'prod'"):
        pull(f"{funnel}@prod", api.url, token=api.token, cache_dir=cache_dir)
    with pytest.raises(ApiRefusedError, match="no primitive named 'nothing-here'"):
        pull("nothing-here", api.url, token=api.token, cache_dir=cache_dir)
    assert not (cache_dir / funnel).exists()  # nothing cached, never a fallback

    result = cprim(
        tmp_path,
        *("execute", f"{funnel}/9", "--api", api.url, "--token", api.token),
        *("--backend", "sim", "--scene", "funnel"),
    )
    assert result.returncode == 2
    assert error_line(result) == (
        f"cprim: error: cannot pull {funnel}/9: primitive '{funnel}' has no version 9 (HTTP 404)"
    )


def test_a_404_does_not_fall_back_to_the_cache(api, funnel, cache_dir):
    pull(funnel, api.url, token=api.token, cache_dir=cache_dir)
    with contextlib.suppress(NotFoundError):  # no alias prod: nothing to delete
        api.client.primitives.delete_alias(funnel, "prod")
    entry = cache_dir / funnel / "@latest.json"
    (cache_dir / funnel / "@prod.json").write_text(entry.read_text())  # a stale copy
    with pytest.raises(ApiRefusedError, match="has no alias 'prod'"):
        pull(f"{funnel}@prod", api.url, token=api.token, cache_dir=cache_dir)


def test_token_problems(api, funnel, cache_dir):
    with pytest.raises(ApiRefusedError, match=r"needs a token .* --token or CPRIM_TOKEN"):
        pull(funnel, api.url, cache_dir=cache_dir)
    with pytest.raises(ApiRefusedError, match=r"refused the token .*unknown or revoked") as caught:
        pull(funnel, api.url, token=BAD_TOKEN, cache_dir=cache_dir)
    assert caught.value.status == 401
    assert BAD_TOKEN not in str(caught.value)


def _break_axis(path):
    entry = json.loads(path.read_text())
    entry["record"]["compliant_axes"][0] = [0.0, 0.6, -0.8]  # not orthogonal to down
    path.write_text(json.dumps(entry))


def test_a_hand_edited_cache_entry_is_refused_before_any_motion(api, funnel, tmp_path, cache_dir):
    pull(f"{funnel}/1", api.url, token=api.token, cache_dir=cache_dir)
    entry = PrimitiveCache(cache_dir).path(parse_ref(f"{funnel}/1"))
    _break_axis(entry)
    with pytest.raises(InvalidRecordError, match="compliant_axes\\[0\\] is not orthogonal"):
        pull(f"{funnel}/1", api.url, cache_dir=cache_dir)

    result = cprim(
        tmp_path,
        *("execute", f"{funnel}/1", "--api", api.url, "--token", api.token, "--json"),
        *("--backend", "sim", "--scene", "funnel"),
    )
    assert result.returncode == 2
    line = error_line(result)
    assert str(entry) in line
    assert "compliant_axes[0] is not orthogonal to direction" in line
    assert result.stdout == ""  # no run
    assert api.executions(funnel) == []  # nothing ran, nothing reported
