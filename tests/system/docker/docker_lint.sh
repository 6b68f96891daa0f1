#!/usr/bin/env bash
# Static checks of docker/ that need neither a Docker engine nor the network.
#   docker_lint.sh copy-sources  REPO
#   docker_lint.sh targets       REPO "CMAKE_TARGETS"   (the Dockerfile's names that are targets)
#   docker_lint.sh entrypoint    REPO
#   docker_lint.sh packages      REPO
#   docker_lint.sh runtime-libs  REPO BIN_DIR "CMAKE_TARGETS"
#   docker_lint.sh discovery-qos REPO [QOS_DUMP]
# Prints one line per problem and exits 1 if there is any.
set -euo pipefail

check=$1
repo=$2
dockerfile=$repo/docker/Dockerfile
entrypoint=$repo/docker/entrypoint.sh
failures=0
fail() {
  printf 'FAIL: %s\n' "$*"
  failures=$((failures + 1))
}
finish() {
  if [ "$failures" -ne 0 ]; then
    printf '%s: %d problem(s)\n' "$check" "$failures"
    exit 1
  fi
  printf '%s: ok\n' "$check"
}

# The Dockerfile with continuation lines joined and comments dropped, one instruction a line.
instructions() {
  sed -e '/^[[:space:]]*#/d' "$dockerfile" | sed -e ':a' -e '/\\$/{N;s/\\\n/ /;ta' -e '}'
}

# Packages that `apt-get install` adds in the stage named $1 ("FROM image AS $1").
stage_packages() {
  instructions | awk -v stage="$1" '
    /^FROM / { current = (tolower($(NF - 1)) == "as" && $NF == stage); next }
    current && /^RUN / && /apt-get install/ {
      n = split($0, w, /[[:space:]]+/)
      take = 0
      for (i = 1; i <= n; ++i) {
        if (w[i] == "install") { take = 1; continue }
        if (!take) continue
        if (w[i] == "&&" || w[i] == ";") { take = 0; continue }
        if (w[i] ~ /^-/ || w[i] == "") continue
        print w[i]
      }
    }'
}

# The executables the image builds and copies (ARG UVMS_BINARIES="...").
dockerfile_binaries() {
  sed -n 's/^ARG UVMS_BINARIES="\(.*\)"$/\1/p' "$dockerfile" | tr ' ' '\n' | sed '/^$/d'
}

contains() {  # contains WORD LIST...
  local w=$1
  shift
  local x
  for x in "$@"; do [ "$x" = "$w" ] && return 0; done
  return 1
}

case $check in
  copy-sources)
    # Every COPY source (not --from another stage) exists and is not in .dockerignore.
    mapfile -t ignore < <(sed -e '/^[[:space:]]*#/d' -e '/^[[:space:]]*$/d' "$repo/.dockerignore")
    copies=0
    while read -r -a words; do
      if [ "${#words[@]}" -eq 0 ] || [ "${words[0]}" != COPY ]; then continue; fi
      case " ${words[*]} " in *" --from="*) continue ;; esac
      copies=$((copies + 1))
      for ((i = 1; i < ${#words[@]} - 1; ++i)); do
        src=${words[i]}
        case $src in --*) continue ;; esac
        [ -e "$repo/$src" ] || fail "COPY source '$src' does not exist in the repository"
        top=${src%%/*}
        [ "$top" = . ] && continue
        for pattern in "${ignore[@]}"; do
          # shellcheck disable=SC2254  # the .dockerignore line is a glob
          case $top in $pattern) fail "COPY source '$src' is excluded by .dockerignore ($pattern)" ;; esac
        done
      done
    done < <(instructions)
    [ "$copies" -gt 0 ] || fail "no COPY instruction found in $dockerfile"
    for must in .git 'build-*' out; do
      contains "$must" "${ignore[@]}" || fail ".dockerignore does not exclude $must"
    done
    ;;

  targets)
    # Every executable the Dockerfile builds is a target of this CMake project (or the
    # OUTPUT_NAME of one).
    read -r -a targets <<<"${3:-}"
    mapfile -t names < <(dockerfile_binaries)
    [ "${#names[@]}" -gt 0 ] || fail "no ARG UVMS_BINARIES=\"...\" in $dockerfile"
    for name in "${names[@]}"; do
      contains "$name" "${targets[@]}" && continue
      if grep -rqE --include=CMakeLists.txt --include='*.cmake' \
        "OUTPUT_NAME[[:space:]]+\"?$name\"?([[:space:])]|$)" "$repo"; then
        continue
      fi
      fail "'$name' (docker/Dockerfile UVMS_BINARIES) is not a target of the CMake project"
    done
    ;;

  entrypoint)
    # Every service the entrypoint knows runs an executable the image has: one the
    # Dockerfile builds, or a Debian tool from a package the runtime stage installs.
    mapfile -t names < <(dockerfile_binaries)
    mapfile -t runtime < <(stage_packages runtime)
    mapfile -t services < <(sh "$entrypoint" --services)
    [ "${#services[@]}" -ge 11 ] || fail "entrypoint lists ${#services[@]} services, expected 11"
    for s in plant reference disturbance mpc fuzzy supervisor uvmsctl launch sim discovery credentials; do
      contains "$s" "${services[@]}" || fail "entrypoint does not accept service '$s'"
    done
    for s in "${services[@]}"; do
      line=$(UVMS_ENTRYPOINT_DRY_RUN=1 UVMS_BIN_DIR=/nonexistent sh "$entrypoint" "$s" | grep '^exec ')
      eval "set -- ${line#exec }"
      exe=${1##*/}
      case $exe in
        fastdds) contains fastdds-tools "${runtime[@]}" ||
          fail "service '$s' runs fastdds but the runtime stage lacks fastdds-tools" ;;
        provision-credentials)
          # A script the image copies, next to the gen-credentials it calls; it needs openssl.
          instructions | grep -q "^COPY .*tools/security/gen-credentials.* ${1%/*}/\$" &&
            instructions | grep -q "^COPY .*tools/security/provision-credentials.* ${1%/*}/\$" ||
            fail "service '$s' runs $1, which docker/Dockerfile does not copy there (with gen-credentials)"
          contains openssl "${runtime[@]}" ||
            fail "service '$s' needs openssl, which the runtime stage does not install" ;;
        *) contains "$exe" "${names[@]}" ||
          fail "service '$s' runs '$exe', which docker/Dockerfile does not build" ;;
      esac
    done
    ;;

  packages)
    # Build stage = tools/lib/common.sh's list less what only tests, benchmarks, plots and
    # CI use; the runtime stage installs no development package.
    test_only=(libgtest-dev libgmock-dev libbenchmark-dev libfuzzylite-dev
      python3 python3-matplotlib python3-numpy docker-compose tmux
      cyclonedds-dev cyclonedds-tools tcpdump openssl iproute2 nftables)
    # shellcheck disable=SC1091,SC2016
    mapfile -t common < <(bash -c 'source "$1/tools/lib/common.sh"; printf "%s\n" "${UVMS_APT_PACKAGES[@]}"' _ "$repo")
    mapfile -t build < <(stage_packages build)
    mapfile -t runtime < <(stage_packages runtime)
    [ "${#common[@]}" -gt 0 ] || fail "no UVMS_APT_PACKAGES in tools/lib/common.sh"
    [ "${#build[@]}" -gt 0 ] || fail "no apt-get install in the build stage"
    [ "${#runtime[@]}" -gt 0 ] || fail "no apt-get install in the runtime stage"
    for p in "${common[@]}"; do
      contains "$p" "${test_only[@]}" && continue
      contains "$p" "${build[@]}" ||
        fail "tools/lib/common.sh needs '$p': add it to the Dockerfile build stage (or, if only tests use it, to test_only in $0)"
    done
    for p in "${build[@]}"; do
      contains "$p" "${common[@]}" || fail "build stage installs '$p', which tools/lib/common.sh does not list"
    done
    for p in "${runtime[@]}"; do
      case $p in
        *-dev | g++ | gcc | cmake | make | fastddsgen) fail "runtime stage installs build tool/package '$p'" ;;
      esac
    done
    ;;

  runtime-libs)
    # Every shared library a built executable loads comes from a package the runtime stage
    # installs, or from debian:bookworm itself (libc6, libgcc-s1, libstdc++6).
    bin_dir=$3
    read -r -a targets <<<"${4:-}"
    mapfile -t runtime < <(stage_packages runtime)
    base=(libc6 libgcc-s1 libstdc++6)
    command -v dpkg >/dev/null || fail "dpkg not found (this check needs a Debian host)"
    checked=0
    # dpkg -S reads the whole package database each call (about 0.3 s here), and the
    # executables share most of their libraries: each path is looked up once.
    declare -A pkg_of=()
    for name in "${targets[@]}"; do
      exe=$bin_dir/$name
      if [ ! -x "$exe" ]; then
        fail "$name is a target but $exe is not built (build everything before ctest)"
        continue
      fi
      checked=$((checked + 1))
      while read -r lib arrow path _; do
        [ "$arrow" = "=>" ] || continue
        if [ "$path" = not ]; then
          fail "$name: $lib not found"
          continue
        fi
        if [ -z "${pkg_of[$path]+set}" ]; then
          pkg=
          for candidate in "$path" "${path#/usr}" "/usr$path" "$(readlink -f "$path")"; do
            pkg=$(dpkg -S "$candidate" 2>/dev/null | head -n1 | cut -d: -f1) && [ -n "$pkg" ] && break
          done
          pkg_of[$path]=$pkg
        fi
        pkg=${pkg_of[$path]}
        if [ -z "$pkg" ]; then
          fail "$name: $path belongs to no Debian package"
          continue
        fi
        contains "$pkg" "${runtime[@]}" "${base[@]}" ||
          fail "$name needs $lib from '$pkg', which the runtime stage does not install"
      done < <(ldd "$exe")
    done
    [ "$checked" -gt 0 ] || fail "no executable checked (targets: '${4:-}')"
    printf 'checked %d executable(s): %s\n' "$checked" "${targets[*]}"
    ;;

  discovery-qos)
    # config/qos/discovery_client.xml: a transport choice (no endpoint profile: those are
    # endpoints.xml's), one UDPv4 transport, CLIENT of the server compose and the
    # entrypoint start.
    client=$repo/config/qos/discovery_client.xml
    port=$(UVMS_ENTRYPOINT_DRY_RUN=1 sh "$entrypoint" discovery | sed -n "s/.* '-p' '\([0-9]*\)'.*/\1/p")
    grep -q '^  discovery:' "$repo/docker/compose.yaml" || fail "compose.yaml has no 'discovery' service"
    python3 - "$client" "$port" <<'EOF' || failures=$((failures + 1))
import sys
import xml.etree.ElementTree as ET

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
# Server GUID prefix `fastdds discovery -i 0` announces (server id 0).
PREFIX_ID0 = "44.53.00.5f.45.50.52.4f.53.49.4d.41"
client_path, port = sys.argv[1:3]
problems = []
client = ET.parse(client_path).getroot().find(NS + "profiles")
if [e for e in client if e.tag in (NS + "data_writer", NS + "data_reader")]:
    problems.append("endpoint profiles in discovery_client.xml (they belong in endpoints.xml)")
parts = client.findall(NS + "participant")
if len(parts) != 1:
    problems.append("expected exactly one participant profile")
else:
    pc = parts[0]
    if pc.get("profile_name") != "uvms.participant" or pc.get("is_default_profile") != "true":
        problems.append("the participant profile is not the default uvms.participant")
    text = lambda path: (pc.findtext(path, namespaces={"": NS[1:-1]}) or "").strip()
    if text("rtps/useBuiltinTransports") != "false":
        problems.append("useBuiltinTransports is not false (shared memory would be used)")
    kinds = [t.findtext(NS + "type") for t in client.iter(NS + "transport_descriptor")]
    if kinds != ["UDPv4"]:
        problems.append("transports %s, expected one UDPv4" % kinds)
    if text("rtps/builtin/discovery_config/discoveryProtocol") != "CLIENT":
        problems.append("discoveryProtocol is not CLIENT")
    servers = pc.findall(".//" + NS + "RemoteServer")
    if len(servers) != 1:
        problems.append("expected one RemoteServer, found %d" % len(servers))
    else:
        s = servers[0]
        if s.get("prefix") != PREFIX_ID0:
            problems.append("server prefix %s is not server id 0's %s" % (s.get("prefix"), PREFIX_ID0))
        addr = (s.findtext(".//" + NS + "address") or "").strip()
        sport = (s.findtext(".//" + NS + "port") or "").strip()
        if addr != "discovery":
            problems.append("server address %r is not the compose service name 'discovery'" % addr)
        if sport != port:
            problems.append("server port %r, the entrypoint starts the server on %r" % (sport, port))
for p in problems:
    print("FAIL: " + p)
sys.exit(1 if problems else 0)
EOF
    # Fast DDS itself loads it with endpoints.xml (the host name is swapped for localhost:
    # Fast DDS rejects the whole file when a name does not resolve).
    dump=${3:-}
    if [ -n "$dump" ]; then
      tmp=$(mktemp -d)
      trap 'rm -rf "$tmp"' EXIT
      sed 's#<address>discovery</address>#<address>localhost</address>#' "$client" >"$tmp/client.xml"
      "$dump" --qos "$repo/config/qos/endpoints.xml,$tmp/client.xml" >"$tmp/client.txt" 2>"$tmp/client.err" ||
        fail "Fast DDS could not use discovery_client.xml: $(head -c 300 "$tmp/client.err")"
      grep -q 'participant discovery=CLIENT servers=1' "$tmp/client.txt" || fail "not a discovery client once parsed"
    fi
    ;;

  *)
    printf 'unknown check %s\n' "$check"
    exit 2
    ;;
esac
finish
