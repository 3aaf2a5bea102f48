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

x-cprim: &cprim
  build: .
  image: compliant-primitives:latest
  restart: unless-stopped
  volumes:
    - logs:/data
  environment:
    CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim

services:
  zenohd:
    image: eclipse/zenoh:1.10.2
    restart: unless-stopped
    command: ["-l", "tcp/0.0.0.0:7447", "--no-multicast-scouting", "--rest-http-port", "8000"]
    ports:
      - "7447:7447"
    healthcheck:
      test: ["CMD-SHELL", "exec 3<>/dev/tcp/127.0.0.1/8000"]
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
    command:
      - ingest
      - --data-dir=/data/ingest-a
      - --mode=client
      - --connect=tcp/zenohd:7447
      - --key=*/robot_a$$*/ft_sensor/wrench/**
      - --key=*/robot_a$$*/tcp_pose/**
      - --key=*/robot_a$$*/teach/events/**
      - --rotate-on-teach-stop
    depends_on:
      zenohd: {condition: service_healthy}
      postgres: {condition: service_healthy}

  ingest-b:
    <<: *cprim
    command:
      - ingest
      - --data-dir=/data/ingest-b
      - --mode=client
      - --connect=tcp/zenohd:7447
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
  # executor: `cprim execute funnel@latest --api http://localhost:8000 --token T
  # --robot robot_b1 --mode client --connect tcp/localhost:7447 --starts 10`.
  robot-a1:
    <<: *cprim
    profiles: ["sim"]
    restart: "no"
    command: ["sim", "robot", "--scene=funnel", "--robot=robot_a1", "--mode=client",
              "--connect=tcp/zenohd:7447", "--teach=2", "--label=funnel", "--exit-after-teach"]
    depends_on:
      zenohd: {condition: service_healthy}
      ingest-a: {condition: service_started}

  robot-b1:
    <<: *cprim
    profiles: ["sim"]
    command: ["sim", "robot", "--scene=funnel-shifted", "--robot=robot_b1", "--mode=client",
              "--connect=tcp/zenohd:7447"]
    depends_on:
      zenohd: {condition: service_healthy}

volumes:
  logs:
  pgdata:
