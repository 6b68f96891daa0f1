# bash completion for uvmsctl: commands, their options and the values of --axis, --shape,
# mode, echo's topic and help's topic. Source it, or install it as
# share/bash-completion/completions/uvmsctl (cmake --install does).
_uvmsctl() {
  local cur prev cmd i
  cur=${COMP_WORDS[COMP_CWORD]}
  prev=${COMP_WORDS[COMP_CWORD-1]}
  local commands="mode status inject clear list topics echo record plot help"
  local global="--qos --domain --log-level --help"
  local topics="uvms/plant/state uvms/reference/trajectory uvms/disturbance/applied uvms/control/compensation
    uvms/control/command uvms/supervisor/status uvms/health/status uvms/supervisor/mode_request
    uvms/disturbance/request uvms/disturbance/active uvms/request/ack uvms/stats/loop uvms/health/heartbeat"
  cmd=
  for ((i = 1; i < COMP_CWORD; i++)); do
    case ${COMP_WORDS[i]} in
      --qos|--domain|--log-level) ((i++)) ;;
      -*) ;;
      *) cmd=${COMP_WORDS[i]}; break ;;
    esac
  done
  case $prev in
    --axis) COMPREPLY=($(compgen -W "x z pitch link" -- "$cur")); return ;;
    --shape) COMPREPLY=($(compgen -W "step sine square ramp pulse noise chirp" -- "$cur")); return ;;
    --log-level) COMPREPLY=($(compgen -W "trace debug info warn error" -- "$cur")); return ;;
    --qos|--out|--csv|--save|--scenario) COMPREPLY=($(compgen -f -- "$cur")); return ;;
    --clock) COMPREPLY=($(compgen -W "realtime lockstep" -- "$cur")); return ;;
    --start|--at) COMPREPLY=($(compgen -W "now" -- "$cur")); return ;;
  esac
  local opts
  case $cmd in
    "") COMPREPLY=($(compgen -W "$commands $global" -- "$cur")); return ;;
    mode) opts="--at --timeout --vehicle-id"
          [[ $cur != -* ]] && { COMPREPLY=($(compgen -W "mpc rmpf hold" -- "$cur")); return; } ;;
    status) opts="--json --watch --timeout --vehicle-id" ;;
    inject) opts="--axis --shape --amplitude --frequency --period --frequency-end --phase --offset
                  --start --duration --width --seed --timeout --vehicle-id" ;;
    clear) opts="--axis --id --all --timeout --vehicle-id" ;;
    list) opts="--json --timeout --vehicle-id" ;;
    topics) opts="--json --wait" ;;
    echo) opts="--count --json --timeout"
          [[ $cur != -* ]] && { COMPREPLY=($(compgen -W "$topics" -- "$cur")); return; } ;;
    record) opts="--out --duration --timeout --clock --scenario --vehicle-id" ;;
    plot) opts="--window --save --after --csv --timeout --vehicle-id" ;;
    help) COMPREPLY=($(compgen -W "$commands shapes topics domain exit-codes" -- "$cur")); return ;;
  esac
  COMPREPLY=($(compgen -W "$opts --help" -- "$cur"))
}
complete -F _uvmsctl uvmsctl
