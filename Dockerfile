# One image for the fleet services (ingest, api, worker); `docker compose up` builds it.
FROM python:3.11-slim
WORKDIR /app
COPY pyproject.toml README.md ./
COPY schemas schemas
COPY pipeline pipeline
COPY services services
RUN pip install --no-cache-dir .
ENTRYPOINT ["cprim"]
