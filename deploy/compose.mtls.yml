# The fleet with certificate identities: a secrets directory that
# `python -m cprim.services.robotbus.provision DIR --certificate-identities --robot robot_a1 --robot robot_b1 ...`
# wrote (a client certificate per user, no passwords; its router.json5 requires mutual TLS
# and grants by the certificates' common names). On top of docker-compose.yml:
#
#   CPRIM_FLEET_SECRETS=DIR POSTGRES_PASSWORD=... CPRIM_ADMIN_TOKEN=... \
#       docker compose -f docker-compose.yml -f deploy/compose.mtls.yml [--profile sim] up --build
#
# Each client of the router gets the CA, its own certificate and key, and no user or
# password (a router that checks no passwords refuses a session that presents one).

x-database: &database
  CPRIM_DATABASE_URL: postgresql+psycopg://cprim:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD}@postgres:5432/cprim

services:
  zenohd:
    secrets: !override [zenoh_router_config, zenoh_ca, zenoh_router_cert, zenoh_router_key]

  ingest-a:
    environment: !override
      <<: *database
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
      CPRIM_ZENOH_TLS_CERT: /run/secrets/zenoh_ingest_cert
      CPRIM_ZENOH_TLS_KEY: /run/secrets/zenoh_ingest_key
    secrets: !override [zenoh_ca, zenoh_ingest_cert, zenoh_ingest_key]

  ingest-b:
    environment: !override
      <<: *database
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
      CPRIM_ZENOH_TLS_CERT: /run/secrets/zenoh_ingest_cert
      CPRIM_ZENOH_TLS_KEY: /run/secrets/zenoh_ingest_key
    secrets: !override [zenoh_ca, zenoh_ingest_cert, zenoh_ingest_key]

  robot-a1:
    environment: !override
      <<: *database
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
      CPRIM_ZENOH_TLS_CERT: /run/secrets/zenoh_robot_a1_cert
      CPRIM_ZENOH_TLS_KEY: /run/secrets/zenoh_robot_a1_key
    secrets: !override [zenoh_ca, zenoh_robot_a1_cert, zenoh_robot_a1_key]

  robot-b1:
    environment: !override
      <<: *database
      CPRIM_ZENOH_TLS_ROOT_CA: /run/secrets/zenoh_ca
      CPRIM_ZENOH_TLS_CERT: /run/secrets/zenoh_robot_b1_cert
      CPRIM_ZENOH_TLS_KEY: /run/secrets/zenoh_robot_b1_key
    secrets: !override [zenoh_ca, zenoh_robot_b1_cert, zenoh_robot_b1_key]

secrets:
  # The password form's files, which this directory does not have.
  zenoh_users: !reset null
  zenoh_ingest_password: !reset null
  zenoh_robot_a1_password: !reset null
  zenoh_robot_b1_password: !reset null
  zenoh_ingest_cert:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/ingest.pem
  zenoh_ingest_key:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/ingest.key
  zenoh_robot_a1_cert:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/robot_a1.pem
  zenoh_robot_a1_key:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/robot_a1.key
  zenoh_robot_b1_cert:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/robot_b1.pem
  zenoh_robot_b1_key:
    file: ${CPRIM_FLEET_SECRETS:?set CPRIM_FLEET_SECRETS}/tls/robot_b1.key
