# One image for the fleet services (ingest, api, worker); `docker compose up` builds it.
# The base tag is the Python the project is tested on; the packages come from uv.lock,
# each at its locked version and hash.
FROM python:3.11.7-slim-bookworm
ARG UV_VERSION=0.13.15
ENV UV_PROJECT_ENVIRONMENT=/opt/venv \
    UV_COMPILE_BYTECODE=1 \
    UV_LINK_MODE=copy \
    UV_PYTHON_DOWNLOADS=never \
    PATH=/opt/venv/bin:$PATH
RUN pip install --no-cache-dir "uv==${UV_VERSION}"
WORKDIR /app
COPY pyproject.toml uv.lock README.md ./
# The dependencies first, in a layer of their own: a source change does not reinstall them.
RUN uv sync --locked --no-install-project --no-cache
COPY cprim cprim
COPY schemas schemas
COPY pipeline pipeline
COPY services services
RUN uv sync --locked --no-editable --no-cache
ENTRYPOINT ["cprim"]
