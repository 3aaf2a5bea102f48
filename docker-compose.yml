# The fleet shape: a zenohd router, PostgreSQL, two ingest processes partitioned by key
# expression, the API and two learning workers sharing one log volume.
#
#   POSTGRES_PASSWORD=... CPRIM_ADMIN_TOKEN=... docker compose up --build
#
# Robots (rmw_zenoh, or zenoh-bridge-ros2dds) connect to the router on port 7447. Robots
# whose namespace starts with "robot_a" are recorded by ingest-a, "robot_b" by ingest-b
# (zenoh's `$*` matches within one key chunk). Both catalogue into PostgreSQL; the workers
# read the files from the shared volume at the same paths. `--profile sim` adds two
# simulated robots (below).
#
# The router is secured (deploy/zenohd/router.json5): TLS only, every session authenticated
# by user and password, and access control by role: only `executor` may command robots,
# only `robot` may publish state, `ingest` may record it. The credentials come from a
# directory that `python -m services.robotbus.provision DIR` writes, given as
# CPRIM_FLEET_SECRETS=DIR and mounted as Docker secrets (README "The fleet shape").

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
x-zenoh-robot: &zenoh-robot
  CPRIM_ZENOH_USER: robot
  CPRIM_ZENOH_PASSWORD_FILE: /run/secrets/zenoh_robot_password
  CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca

services:
  zenohd:
    image: eclipse/zenoh:1.10.2
    restart: unless-stopped
    # No REST plugin: its HTTP port would reach every key without credentials.
    command: ["-c", "/etc/zenoh/router.json5"]
    volumes:
      - ./deploy/zenohd/router.json5:/etc/zenoh/router.json5:ro
    secrets: [zenoh_users, zenoh_ca, zenoh_router_cert, zenoh_router_key]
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
      - "8000:8000"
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
    environment: *zenoh-robot
    secrets: [zenoh_robot_password, zenoh_ca]
    command: ["sim", "robot", "--scene=funnel", "--robot=robot_a1", "--mode=client",
              "--connect=tls/zenohd:7447", "--teach=2", "--label=funnel", "--exit-after-teach"]
    depends_on:
      zenohd: {condition: service_healthy}
      ingest-a: {condition: service_started}

  robot-b1:
    <<: *cprim
    profiles: ["sim"]
    environment: *zenoh-robot
    secrets: [zenoh_robot_password, zenoh_ca]
    command: ["sim", "robot", "--scene=funnel-shifted", "--robot=robot_b1", "--mode=client",
              "--connect=tls/zenohd:7447"]
    depends_on:
      zenohd: {condition: service_healthy}

volumes:
  logs:
  pgdata:

# Written by `python -m services.robotbus.provision DIR` (README "The fleet shape").
secrets:
  zenoh_users:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS (python -m services.robotbus.provision DIR)}/users.txt
  zenoh_ca:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/ca.pem
  zenoh_router_cert:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/router.pem
  zenoh_router_key:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/router.key
  zenoh_ingest_password:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/ingest.password
  zenoh_robot_password:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/robot.password
