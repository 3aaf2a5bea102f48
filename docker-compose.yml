# The fleet shape: a zenohd router, PostgreSQL, two ingest processes partitioned by key
# expression, the API and two learning workers sharing one log volume.
#
#   CPRIM_FLEET_SECRETS=... POSTGRES_PASSWORD=... CPRIM_ADMIN_TOKEN=... docker compose up --build
#
# Robots (rmw_zenoh, or zenoh-bridge-ros2dds) connect to the router on port 7447, the only
# port published on every interface: TLS only, and every session authenticated. Robots
# whose namespace starts with "robot_a" are recorded by ingest-a, "robot_b" by ingest-b
# (zenoh's `$*` matches within one key chunk). Both catalogue into PostgreSQL; the workers
# read the files from the shared volume at the same paths. `--profile sim` adds two
# simulated robots (below).
#
# The router's config and credentials come from a directory that
# `python -m cprim.services.robotbus.provision DIR --robot NAME ...` writes, given as
# CPRIM_FLEET_SECRETS=DIR and mounted as Docker secrets (README "The fleet shape"): its
# router.json5 grants per robot (robot R publishes only R's state and receives only R's
# commands; only an executor commands robots, only the robots it is provisioned for;
# `ingest` records the state). A directory of the older per-role form (no router.json5) runs
# with CPRIM_ZENOH_ROUTER_CONFIG=./deploy/zenohd/router.json5. `--profile sim` needs the
# users robot_a1 and robot_b1 (provision --robot robot_a1 --robot robot_b1 ...).
#
# The API is published on 127.0.0.1:8000 only: give it to other machines through a reverse
# proxy that terminates TLS (its tokens travel in a header), not by publishing the port.

x-cprim: &cprim
  build: .
  image: compliant-primitives:latest
  restart: unless-stopped
  volumes:
    - logs:/data
  environment:
    CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim

# Each role's Zenoh credentials (Docker secrets below; CPRIM_ZENOH_* as `cprim` reads them).
x-zenoh-ingest: &zenoh-ingest
  CPRIM_ZENOH_USER: ingest
  CPRIM_ZENOH_PASSWORD_FILE: /run/secrets/zenoh_ingest_password
  CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca

services:
  zenohd:
    image: eclipse/zenoh:1.10.2
    restart: unless-stopped
    # No REST plugin: its HTTP port would reach every key without credentials.
    command: ["-c", "/run/secrets/zenoh_router_config"]
    secrets: [zenoh_router_config, zenoh_users, zenoh_ca, zenoh_router_cert, zenoh_router_key]
    ports:
      - "7447:7447"
    healthcheck:
      test: ["CMD-SHELL", "exec 3<>/dev/tcp/127.0.0.1/7447"]
      interval: 5s
      timeout: 3s
      retries: 10

  postgres:
    image: postgres:15
    restart: unless-stopped
    environment:
      POSTGRES_USER: cprim
      POSTGRES_DB: cprim
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U cprim -d cprim"]
      interval: 5s
      timeout: 3s
      retries: 10

  ingest-a:
    <<: *cprim
    environment:
      <<: *zenoh-ingest
      CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim
    secrets: [zenoh_ingest_password, zenoh_ca]
    command:
      - ingest
      - --data-dir=/data/ingest-a
      - --mode=client
      - --connect=tls/zenohd:7447
      - --key=*/robot_a$$*/ft_sensor/wrench/**
      - --key=*/robot_a$$*/tcp_pose/**
      - --key=*/robot_a$$*/teach/events/**
      - --rotate-on-teach-stop
    depends_on:
      zenohd: {condition: service_healthy}
      postgres: {condition: service_healthy}

  ingest-b:
    <<: *cprim
    environment:
      <<: *zenoh-ingest
      CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim
    secrets: [zenoh_ingest_password, zenoh_ca]
    command:
      - ingest
      - --data-dir=/data/ingest-b
      - --mode=client
      - --connect=tls/zenohd:7447
      - --key=*/robot_b$$*/ft_sensor/wrench/**
      - --key=*/robot_b$$*/tcp_pose/**
      - --key=*/robot_b$$*/teach/events/**
      - --rotate-on-teach-stop
    depends_on:
      zenohd: {condition: service_healthy}
      postgres: {condition: service_healthy}

  api:
    <<: *cprim
    command: ["serve", "--data-dir=/data/api", "--host=0.0.0.0", "--port=8000", "--no-worker"]
    environment:
      CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim
      CPRIM_ADMIN_TOKEN: ${CPRIM_ADMIN_TOKEN:?set CPRIM_ADMIN_TOKEN}
    ports:
      - "127.0.0.1:8000:8000"  # this host only (a reverse proxy for others: see the top)
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/readyz', timeout=3)"]
      interval: 5s
      timeout: 5s
      retries: 20
    depends_on:
      postgres: {condition: service_healthy}

  worker-1:
    <<: *cprim
    command: ["worker", "--data-dir=/data/api"]
    depends_on:
      api: {condition: service_healthy}

  worker-2:
    <<: *cprim
    command: ["worker", "--data-dir=/data/api"]
    depends_on:
      api: {condition: service_healthy}

  # `--profile sim`: simulated robots in the fleet, clients of the router like the rest.
  # robot_a1 demonstrates the funnel twice (recorded by ingest-a); robot_b1 waits for an
  # executor (on the host, with the executor's credentials): `cprim execute funnel@latest
  # --api http://localhost:8000 --token T --robot robot_b1 --mode client
  # --connect tls/localhost:7447 --zenoh-user executor
  # --zenoh-password-file $CPRIM_FLEET_SECRETS/executor.password
  # --zenoh-tls-root-ca $CPRIM_FLEET_SECRETS/tls/ca.pem --starts 10`.
  robot-a1:
    <<: *cprim
    profiles: ["sim"]
    restart: "no"
    environment:
      CPRIM_ZENOH_USER: robot_a1
      CPRIM_ZENOH_PASSWORD_FILE: /run/secrets/zenoh_robot_a1_password
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
    secrets: [zenoh_robot_a1_password, zenoh_ca]
    command: ["sim", "robot", "--scene=funnel", "--robot=robot_a1", "--mode=client",
              "--connect=tls/zenohd:7447", "--teach=2", "--label=funnel", "--exit-after-teach"]
    depends_on:
      zenohd: {condition: service_healthy}
      ingest-a: {condition: service_started}

  robot-b1:
    <<: *cprim
    profiles: ["sim"]
    environment:
      CPRIM_ZENOH_USER: robot_b1
      CPRIM_ZENOH_PASSWORD_FILE: /run/secrets/zenoh_robot_b1_password
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
    secrets: [zenoh_robot_b1_password, zenoh_ca]
    command: ["sim", "robot", "--scene=funnel-shifted", "--robot=robot_b1", "--mode=client",
              "--connect=tls/zenohd:7447"]
    depends_on:
      zenohd: {condition: service_healthy}

volumes:
  logs:
  pgdata:

# Written by `python -m cprim.services.robotbus.provision DIR --robot ...` (README "The fleet shape").
secrets:
  zenoh_router_config:
    file: ${CPRIM_ZENOH_ROUTER_CONFIG:-${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/router.json5}
  zenoh_users:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS (python -m cprim.services.robotbus.provision DIR)}/users.txt
  zenoh_ca:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/ca.pem
  zenoh_router_cert:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/router.pem
  zenoh_router_key:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/router.key
  zenoh_ingest_password:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/ingest.password
  zenoh_robot_a1_password:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/robot_a1.password
  zenoh_robot_b1_password:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/robot_b1.password
