"""``cprim primitives learn|list|show|versions|alias``: primitives from the terminal.

``learn NAME --robot R`` sends the segments that R's teach events mark (a teach ``start``
to its ``stop``, in R's closed logs whose time range reaches into ``--since``/``--until``)
to ``POST /primitives``; ``--segment`` and ``--log`` add demonstrations by id.
"""

# No `from __future__ import annotations` here: typer reads each command's annotations
# twice at start-up, and string annotations cost an eval each time (services/cli_help.py).

import re
import time
from datetime import datetime
from typing import TYPE_CHECKING, Annotated

import typer

from cprim.services.cli_inputs import (
    ContactTorqueOption,
    DrivenShareOption,
    HoldSigmaOption,
    MinRotationOption,
    MinTotalRotationOption,
    ReferencePointOption,
    RotationSigmaOption,
    TorqueResidualOption,
    TranslationOnlyOption,
)
from cprim.services.client.cli_common import (
    JsonOption,
    TokenOption,
    UrlOption,
    connect,
    console,
    failures,
    note,
    print_json,
)
from cprim.services.errors import InvalidArgumentError

if TYPE_CHECKING:
    from cprim.schemas.api import PrimitiveView, SegmentView
    from cprim.services.client.client import Client
    from cprim.services.client.primitives import Demonstration, VersionRecord

primitives_app = typer.Typer(
    help="Primitives: learn, list, show, versions, aliases.", no_args_is_help=True
)

_AGO = re.compile(r"^\s*(?P<value>[0-9]+(?:\.[0-9]+)?)\s*(?P<unit>[smhd])\s*$")
_UNIT_S = {"s": 1, "m": 60, "h": 3600, "d": 86400}
_TIME_FORMS = (
    "an ISO 8601 time (2026-05-01T14:00, local unless it names a zone) or a time ago "
    "(90s, 30m, 2h, 1d)"
)

NameArgument = Annotated[str, typer.Argument(help="The primitive's name.")]


def parse_time(text: str | None, flag: str, now_ns: int) -> int | None:
    """``--since``/``--until``: nanoseconds since the epoch (``None`` if not given).

    Raises
    ------
    InvalidArgumentError
        Naming the flag and the forms it takes.
    """
    if text is None:
        return None
    ago = _AGO.match(text)
    if ago is not None:
        return now_ns - round(float(ago["value"]) * _UNIT_S[ago["unit"]] * 1e9)
    try:
        moment = datetime.fromisoformat(text.strip())
    except ValueError:
        raise InvalidArgumentError(f"{flag} {text!r}: expected {_TIME_FORMS}") from None
    return round(moment.astimezone().timestamp() * 1e9)


def _taught(
    client: "Client", robot: str, since: str | None, until: str | None, label: str | None
) -> "list[SegmentView]":
    from cprim.services.client.tables import stamp

    now_ns = time.time_ns()
    since_ns, until_ns = parse_time(since, "--since", now_ns), parse_time(until, "--until", now_ns)
    if since_ns is not None and until_ns is not None and until_ns <= since_ns:
        raise InvalidArgumentError(f"--until {until!r} is not after --since {since!r}")
    found = client.logs.taught_segments(robot, since_ns=since_ns, until_ns=until_ns, label=label)
    start = f" from {stamp(since_ns)}" if since_ns is not None else ""
    end = f" until {stamp(until_ns)}" if until_ns is not None else ""
    where = f"closed logs{start}{end}"
    if not found:
        recording = len(client.logs.list(robot=robot, status="recording").logs)
        still = f"; {recording} of its logs still recording" if recording else ""
        labelled = f" labelled {label!r}" if label else ""
        raise InvalidArgumentError(
            f"robot {robot!r} has no demonstrations{labelled} marked by teach events in its "
            f"{where}{still}: see `cprim logs list --robot {robot}`"
        )
    note(f"{len(found)} demonstration(s) marked by teach events in {robot}'s {where}")
    return found


def _by_id(flag: str, key: str, ids: list[str]) -> "list[Demonstration]":
    from pydantic import ValidationError

    from cprim.schemas.api import DemonstrationRef

    refs: list[Demonstration] = []
    for given in ids:
        try:
            refs.append(DemonstrationRef.model_validate({key: given}))
        except ValidationError as exc:
            raise InvalidArgumentError(f"{flag} {given!r}: {exc.errors()[0]['msg']}") from None
    return refs


@primitives_app.command("learn")
def learn(
    name: NameArgument,
    robot: Annotated[
        str | None, typer.Option(help="Learn from the segments this robot's teach events mark.")
    ] = None,
    since: Annotated[
        str | None, typer.Option(help="Only --robot's logs from then on (2h, 1d, ISO 8601).")
    ] = None,
    until: Annotated[
        str | None, typer.Option(help="Only --robot's logs until then (ISO 8601, 30m).")
    ] = None,
    label: Annotated[
        str | None, typer.Option(help="Only --robot's segments of this label.")
    ] = None,
    segment: Annotated[
        list[str] | None, typer.Option(help="A segment id to learn from (repeatable).")
    ] = None,
    log: Annotated[
        list[str] | None, typer.Option(help="A whole log's id to learn from (repeatable).")
    ] = None,
    param: Annotated[
        list[str] | None,
        typer.Option("--param", help="Learning parameter NAME=VALUE (repeatable)."),
    ] = None,
    wait: Annotated[
        bool, typer.Option("--wait", help="Wait for the version and print it.")
    ] = False,
    wait_s: Annotated[float, typer.Option(min=0.0, help="Wait at most this long, s.")] = 300.0,
    reference_point: ReferencePointOption = None,
    translation_only: TranslationOnlyOption = False,
    contact_torque_nm: ContactTorqueOption = None,
    torque_residual_nm: TorqueResidualOption = None,
    min_rotation_deg: MinRotationOption = None,
    sigma_rad2: RotationSigmaOption = None,
    hold_sigma_rad2: HoldSigmaOption = None,
    min_total_rotation_deg: MinTotalRotationOption = None,
    driven_share: DrivenShareOption = None,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Learn a new version of NAME; print its job, or the version.

    Scope primitives:write. Version 2 when every demonstration carries orientation and
    torque (as cprim learn), about --reference-point.

    --since/--until: ISO 8601 (local unless zoned) or ago (90s, 30m, 2h, 1d), on log times.
    """
    from cprim.services.cli_inputs import learning_params, rotation_choices
    from cprim.services.client.summary import print_record
    from cprim.services.client.tables import jobs_table

    with failures():
        point, rotation, _flag = rotation_choices(
            reference_point,
            translation_only,
            {
                "contact_torque_nm": contact_torque_nm,
                "torque_residual_nm": torque_residual_nm,
                "min_rotation_deg": min_rotation_deg,
                "sigma_rad2": sigma_rad2,
                "hold_sigma_rad2": hold_sigma_rad2,
                "min_total_rotation_deg": min_total_rotation_deg,
                "driven_share": driven_share,
            },
        )
        reference_point_m = None if point is None else [float(v) for v in point]
        if robot is None and (since or until or label):
            raise InvalidArgumentError(
                "--since, --until and --label select among --robot's logs: give --robot"
            )
        if robot is None and not segment and not log:
            raise InvalidArgumentError("give --robot, --segment or --log: what to learn from")
        params = learning_params(param) if param else None
        with connect(url, token) as client:
            demonstrations: list[Demonstration] = []
            if robot is not None:
                demonstrations += _taught(client, robot, since, until, label)
            demonstrations += _by_id("--segment", "segment_id", segment or [])
            demonstrations += _by_id("--log", "log_id", log or [])
            if not wait:
                job = client.primitives.submit(
                    name,
                    demonstrations,
                    params=params,
                    reference_point_m=reference_point_m,
                    rotation_params=rotation,
                    translation_only=translation_only,
                )
            else:
                version = client.primitives.learn(
                    name,
                    demonstrations,
                    params=params,
                    reference_point_m=reference_point_m,
                    rotation_params=rotation,
                    translation_only=translation_only,
                    wait_s=wait_s,
                    on_change=lambda j: note(f"job {j.id}: {j.state}"),
                )
    if not wait:
        if as_json:
            print_json(job)
            return
        console().print(jobs_table(job))
        note(f"queued: follow it with `cprim jobs show {job.id} --wait`")
        return
    if as_json:
        print_json(version.body)
        return
    note(f"learned {version.name} version {version.number} (job {version.job_id or '-'})")
    print_record(version.record, console(), title=f"{version.name} version {version.number}")


@primitives_app.command("list")
def list_primitives(
    limit: Annotated[int | None, typer.Option(help="At most this many (1000).")] = None,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """List the primitives with their latest version."""
    from cprim.services.client.tables import primitives_table

    with failures(), connect(url, token) as client:
        body = client.primitives.list(limit=limit)
    if as_json:
        print_json(body)
    else:
        console().print(primitives_table(body))


@primitives_app.command("show")
def show(
    ref: Annotated[
        str,
        typer.Argument(help="NAME (the primitive), NAME@ALIAS or NAME/VERSION (its record)."),
    ],
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Show a primitive (aliases, latest record) or a version's record."""
    from cprim.services.client.summary import print_record
    from cprim.services.client.tables import when
    from cprim.services.executor.refs import parse_ref

    primitive: PrimitiveView | None = None
    version: VersionRecord | None = None
    with failures(), connect(url, token) as client:
        parsed = parse_ref(ref)
        if parsed.version is not None:
            version = client.primitives.version(parsed.name, parsed.version)
        elif "@" in ref:
            version = client.primitives.by_alias(parsed.name, str(parsed.alias))
        else:
            primitive = client.primitives.get(parsed.name)
            version = client.primitives.by_alias(parsed.name) if primitive.versions else None
    if as_json:
        if primitive is not None:
            print_json(primitive)
        elif version is not None:
            print_json(version.body)
        return
    out = console()
    if primitive is not None:
        aliases = ", ".join(f"{a} -> {n}" for a, n in sorted(primitive.aliases.items()))
        out.print(
            f"[bold]{primitive.name}[/]: {len(primitive.versions)} version(s) since "
            f"{when(primitive.created_at)}; aliases: {aliases or 'none'}"
        )
    if version is not None:
        title = f"{version.name} version {version.number}"
        print_record(version.record, out, title=title)
        out.print(f"ETag {version.etag}, job {version.job_id or '-'}, {when(version.created_at)}")


@primitives_app.command("versions")
def versions(
    name: NameArgument,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """List a primitive's versions: axes, aliases, runs reported.

    --json prints the primitive (the API's body).
    """
    from cprim.services.client.tables import versions_table

    with failures(), connect(url, token) as client:
        primitive = client.primitives.get(name)
    if as_json:
        print_json(primitive)
    else:
        console().print(versions_table(primitive))


@primitives_app.command("alias")
def alias(
    name: NameArgument,
    alias_name: Annotated[str, typer.Argument(metavar="ALIAS", help="The alias.")],
    version: Annotated[
        int | None, typer.Argument(help="Point the alias at this version (scope admin).")
    ] = None,
    delete: Annotated[bool, typer.Option("--delete", help="Remove the alias (admin).")] = False,
    as_json: JsonOption = False,
    url: UrlOption = None,
    token: TokenOption = None,
) -> None:
    """Show the version an alias names; with VERSION, point it there.

    --delete removes the alias.
    """
    with failures():
        if delete and version is not None:
            raise InvalidArgumentError("give VERSION (to set the alias) or --delete, not both")
        with connect(url, token) as client:
            if delete:
                client.primitives.delete_alias(name, alias_name)
                note(f"alias {name}@{alias_name} removed")
                return
            if version is not None:
                view = client.primitives.set_alias(name, alias_name, version)
            else:
                view = client.primitives.alias(name, alias_name)
    if as_json:
        print_json(view)
    else:
        console().print(f"{view.name}@{view.alias} -> version {view.version}")


__all__ = ["parse_time", "primitives_app"]
