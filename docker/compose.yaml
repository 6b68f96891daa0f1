# uvms-rmpf: one container per DDS participant, all from one image (docker/Dockerfile).
#   docker build -f docker/Dockerfile -t uvms-rmpf .     (repository root)
#   docker compose -f docker/compose.yaml up
#   docker compose -f docker/compose.yaml run --rm tools uvmsctl status
#   UVMS_INSECURE=1 UVMS_QOS=discovery docker compose -f docker/compose.yaml --profile discovery up
# Secured by default (docs/security.md): the one-shot `credentials` service generates the
# CAs into the volume uvms-ca on first start (later starts keep them and reissue expiring
# identities), and gives each service a volume with only its own identity, mounted
# read-only. UVMS_INSECURE=1 runs everything open.
# Variables: UVMS_DOMAIN_ID (0), UVMS_QOS (udp | discovery), UVMS_SCENARIO (a path in the
# image), UVMS_CLOCK, UVMS_VEHICLE_ID, UVMS_LOG_LEVEL, UVMS_IMAGE, UVMS_INSECURE (0). See
# docs/deploy.md. Checked without an engine by `docker-compose -f docker/compose.yaml config -q` (ctest).

x-uvms-service: &uvms-service
  image: ${UVMS_IMAGE:-uvms-rmpf:latest}
  build:
    context: ..
    dockerfile: docker/Dockerfile
  # docker-init as PID 1: forwards SIGTERM on `docker compose stop`, reaps children.
  init: true
  # As uvms-launch (docs/reliability.md, "Supervision"): a run that ends exits 0 and stays
  # down; a crashed service is started again at most 5 times and rejoins the running loop
  # while the plant holds (docker's own back-off). The plant does not restart (below).
  restart: on-failure:5
  environment:
    # UDP only: shared memory does not cross the containers' IPC namespaces.
    UVMS_QOS: ${UVMS_QOS:-udp}
    UVMS_DOMAIN_ID: ${UVMS_DOMAIN_ID:-0}
    UVMS_SCENARIO: ${UVMS_SCENARIO:-/usr/local/share/uvms/config/paper.json}
    UVMS_OUT: /var/lib/uvms/out
    UVMS_CLOCK: ${UVMS_CLOCK:-}
    UVMS_VEHICLE_ID: ${UVMS_VEHICLE_ID:-}
    UVMS_LOG_LEVEL: ${UVMS_LOG_LEVEL:-info}
    UVMS_INSECURE: ${UVMS_INSECURE:-0}
  depends_on:
    credentials:
      condition: service_completed_successfully
  # The services write no heartbeat file (stats only on exit): the check is that the
  # service's process runs.
  healthcheck: &uvms-health
    interval: 10s
    timeout: 3s
    retries: 3
    start_period: 5s

services:
  plant:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-plant:/run/uvms/creds:ro]
    # State 0 waits until every PlantState reader (reference, disturbance, supervisor,
    # fuzzy, mpc) matched, so the loop starts with all of them. 6 with a recorder in the domain.
    command: ["plant", "--min-state-readers", "5"]
    # The vehicle itself: a new plant would start the simulation over, so a crash ends it.
    restart: "no"
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "plant"]

  reference:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-reference:/run/uvms/creds:ro]
    command: ["reference"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "reference"]

  disturbance:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-disturbance:/run/uvms/creds:ro]
    command: ["disturbance"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "disturbance"]

  mpc:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-mpc:/run/uvms/creds:ro]
    command: ["mpc"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "mpc"]

  fuzzy:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-fuzzy:/run/uvms/creds:ro]
    command: ["fuzzy"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "fuzzy"]

  supervisor:
    <<: *uvms-service
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-supervisor:/run/uvms/creds:ro]
    command: ["supervisor"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "supervisor"]

  # Operator CLI, started on demand: docker compose run --rm tools uvmsctl ARGS...
  tools:
    <<: *uvms-service
    profiles: ["tools"]
    volumes: [uvms-out:/var/lib/uvms/out, uvms-creds-uvmsctl:/run/uvms/creds:ro]
    restart: "no"
    command: ["uvmsctl", "status"]
    healthcheck:
      disable: true

  # Fast DDS discovery server (Debian fastdds-tools). The services use it when started with
  # UVMS_QOS=discovery (config/qos/discovery_client.xml names this host, `discovery`).
  discovery:
    <<: *uvms-service
    profiles: ["discovery"]
    volumes: [uvms-out:/var/lib/uvms/out]
    restart: unless-stopped
    command: ["discovery"]
    healthcheck:
      <<: *uvms-health
      test: ["CMD", "uvms-entrypoint", "health", "discovery"]

  # Runs to completion before any other service starts (depends_on above); exits 0 at
  # once with UVMS_INSECURE=1.
  credentials:
    image: ${UVMS_IMAGE:-uvms-rmpf:latest}
    build:
      context: ..
      dockerfile: docker/Dockerfile
    command: ["credentials"]
    restart: "no"
    environment:
      UVMS_INSECURE: ${UVMS_INSECURE:-0}
    volumes:
      - uvms-ca:/var/lib/uvms/ca
      - uvms-creds-plant:/run/uvms/identities/plant
      - uvms-creds-reference:/run/uvms/identities/reference
      - uvms-creds-disturbance:/run/uvms/identities/disturbance
      - uvms-creds-mpc:/run/uvms/identities/mpc
      - uvms-creds-fuzzy:/run/uvms/identities/fuzzy
      - uvms-creds-supervisor:/run/uvms/identities/supervisor
      - uvms-creds-uvmsctl:/run/uvms/identities/uvmsctl

volumes:
  uvms-out:
  uvms-ca:
  uvms-creds-plant:
  uvms-creds-reference:
  uvms-creds-disturbance:
  uvms-creds-mpc:
  uvms-creds-fuzzy:
  uvms-creds-supervisor:
  uvms-creds-uvmsctl:
