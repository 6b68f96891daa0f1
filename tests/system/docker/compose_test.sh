#!/usr/bin/env bash
# docker/compose.yaml validates (docker-compose v1 needs no engine for `config`) and
# describes the deployment the docs promise.
#   compose_test.sh REPO
# Exit 77 (ctest SKIP_RETURN_CODE) only when docker-compose is not installed.
set -euo pipefail

repo=$1
compose=$repo/docker/compose.yaml
if ! command -v docker-compose >/dev/null; then
  echo "SKIP: docker-compose is not installed (Debian package docker-compose, in tools/lib/common.sh)"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() {
  printf 'FAIL: %s\n' "$*"
  failures=$((failures + 1))
}

# No variable of the caller's may change what is checked.
unset UVMS_DOMAIN_ID UVMS_QOS UVMS_SCENARIO UVMS_CLOCK UVMS_VEHICLE_ID UVMS_LOG_LEVEL UVMS_IMAGE UVMS_INSECURE
cd "$tmp"  # no stray .env file is read

docker-compose -f "$compose" config -q || fail "docker-compose config -q rejects compose.yaml"
docker-compose -f "$compose" --profile tools --profile discovery config >"$tmp/default.yaml" ||
  fail "config with all profiles"
UVMS_DOMAIN_ID=7 UVMS_QOS=discovery UVMS_INSECURE=1 docker-compose -f "$compose" --profile tools \
  --profile discovery config >"$tmp/domain7.yaml" || fail "config with UVMS_DOMAIN_ID=7"
docker-compose -f "$compose" -f "$repo/docker/compose.host.yaml" --profile tools --profile discovery \
  config >"$tmp/host.yaml" || fail "config with compose.host.yaml"
sh "$repo/docker/entrypoint.sh" --services >"$tmp/services.txt"
# The identity folders the image creates for the credentials volumes (docker/Dockerfile).
sed -n 's/.*for id in \([a-z ]*\); do mkdir -p \/run\/uvms\/identities.*/\1/p' "$repo/docker/Dockerfile" \
  >"$tmp/image_identities.txt"

python3 - "$tmp" <<'EOF' || failures=$((failures + 1))
import sys
import yaml

tmp = sys.argv[1]
load = lambda name: yaml.safe_load(open("%s/%s" % (tmp, name)))
default, domain7, host = load("default.yaml"), load("domain7.yaml"), load("host.yaml")
entrypoint_services = open(tmp + "/services.txt").read().split()
problems = []
dds = ["plant", "reference", "disturbance", "mpc", "fuzzy", "supervisor"]
services = default.get("services", {})
expected = set(dds) | {"tools", "discovery", "credentials"}
if set(services) != expected:
    problems.append("services %s, expected %s" % (sorted(services), sorted(expected)))
images = {s.get("image") for s in services.values()}
if len(images) != 1:
    problems.append("services use several images: %s" % sorted(map(str, images)))
# Secured by default: every DDS participant (the services and the tools) reads only its own
# identity, from a volume the one-shot credentials service fills before any of them starts.
identity = {n: n for n in dds}
identity["tools"] = "uvmsctl"
creds = services.get("credentials", {})
creds_mounts = {str(v).split(":")[1]: str(v).split(":")[0] for v in creds.get("volumes", [])}
if creds_mounts.get("/var/lib/uvms/ca") != "uvms-ca":
    problems.append("credentials: the CA volume uvms-ca is not mounted at /var/lib/uvms/ca")
image_ids = open(tmp + "/image_identities.txt").read().split()
if sorted(image_ids) != sorted(identity.values()):
    problems.append("docker/Dockerfile creates identity folders %s, expected %s" % (image_ids, sorted(identity.values())))
if creds.get("restart") != "no" or creds.get("profiles"):
    problems.append("credentials: must run once on every `up` (restart no, no profile)")
for name, ident in sorted(identity.items()):
    s = services.get(name, {})
    vol = "uvms-creds-" + ident
    if creds_mounts.get("/run/uvms/identities/" + ident) != vol:
        problems.append("credentials: does not fill %s at /run/uvms/identities/%s" % (vol, ident))
    if vol + ":/run/uvms/creds:ro" not in [str(v) for v in s.get("volumes", [])]:
        problems.append("%s: does not mount %s read-only at /run/uvms/creds" % (name, vol))
    others = [str(v) for v in s.get("volumes", []) if str(v).startswith("uvms-creds-") and not str(v).startswith(vol + ":")]
    if others or any(str(v).startswith("uvms-ca:") for v in s.get("volumes", [])):
        problems.append("%s: mounts credentials not its own: %s" % (name, others or "uvms-ca"))
    if (s.get("depends_on") or {}).get("credentials", {}).get("condition") != "service_completed_successfully":
        problems.append("%s: does not wait for the credentials service to complete" % name)
    if s.get("environment", {}).get("UVMS_INSECURE") != "0":
        problems.append("%s: UVMS_INSECURE defaults to %r, expected '0' (secured)" % (name, s.get("environment", {}).get("UVMS_INSECURE")))
    if domain7["services"][name]["environment"].get("UVMS_INSECURE") != "1":
        problems.append("%s: UVMS_INSECURE=1 from the caller is not passed" % name)
if domain7["services"]["credentials"].get("environment", {}).get("UVMS_INSECURE") != "1":
    problems.append("credentials: UVMS_INSECURE=1 from the caller is not passed")
for name, s in sorted(services.items()):
    if name == "credentials":
        continue
    command = s.get("command") or []
    if not command or command[0] not in entrypoint_services:
        problems.append("%s: command %s does not start with an entrypoint service" % (name, command))
    env = s.get("environment", {})
    if env.get("UVMS_DOMAIN_ID") != "0":
        problems.append("%s: UVMS_DOMAIN_ID defaults to %r, expected '0'" % (name, env.get("UVMS_DOMAIN_ID")))
    if domain7["services"][name]["environment"].get("UVMS_DOMAIN_ID") != "7":
        problems.append("%s: UVMS_DOMAIN_ID=7 from the caller is not passed" % name)
    if env.get("UVMS_QOS") != "udp":
        problems.append("%s: UVMS_QOS defaults to %r, expected 'udp' (no SHM across containers)" % (name, env.get("UVMS_QOS")))
    if domain7["services"][name]["environment"].get("UVMS_QOS") != "discovery":
        problems.append("%s: UVMS_QOS from the caller is not passed" % name)
    volumes = [v for v in s.get("volumes", []) if str(v).startswith("uvms-out:")]
    if not volumes:
        problems.append("%s: the named output volume uvms-out is not mounted" % name)
    if host["services"][name].get("network_mode") != "host":
        problems.append("%s: compose.host.yaml does not set network_mode host" % name)
    if name == "tools":
        continue
    test = (s.get("healthcheck") or {}).get("test") or []
    if test != ["CMD", "uvms-entrypoint", "health", command[0] if command else "?"]:
        problems.append("%s: healthcheck %s does not check its own service" % (name, test))
    if not s.get("restart"):
        problems.append("%s: no restart policy" % name)
for name in dds:
    s = services.get(name, {})
    if s.get("profiles"):
        problems.append("%s: behind a profile; `up` must start it" % name)
    if (s.get("command") or [None])[0] != name:
        problems.append("%s: runs %s" % (name, s.get("command")))
if services.get("tools", {}).get("profiles") != ["tools"]:
    problems.append("tools: not behind the profile 'tools'")
if services.get("discovery", {}).get("profiles") != ["discovery"]:
    problems.append("discovery: not behind the profile 'discovery'")
for v in ["uvms-out", "uvms-ca"] + ["uvms-creds-" + i for i in identity.values()]:
    if v not in (default.get("volumes") or {}):
        problems.append("no named volume " + v)
for p in problems:
    print("FAIL: " + p)
print("checked %d services" % len(services))
sys.exit(1 if problems else 0)
EOF

if [ "$failures" -ne 0 ]; then
  printf 'compose: %d problem(s)\n' "$failures"
  exit 1
fi
echo "compose: ok"
