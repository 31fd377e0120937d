#!/usr/bin/env bash
# slurm_local.sh - run a private, single-node Slurm cluster on localhost for tests.
#
# Usage:
#   slurm_local.sh start STATE_DIR          install Slurm/munge if missing, start munged (unless a
#                                           working one is already running), slurmctld and slurmd;
#                                           return once the node is idle
#   slurm_local.sh stop  STATE_DIR          cancel remaining jobs and stop exactly the daemons that
#                                           `start STATE_DIR` started
#   slurm_local.sh wait  JOBID [TIMEOUT_S]  wait until a job (or every task of an array job) has
#                                           left the queue; succeed only if it COMPLETED
#
# After `start`, run `source STATE_DIR/env.sh`: it exports SLURM_CONF (and SLURM_LOCAL_STATE_DIR),
# which every Slurm client command (sbatch, squeue, scontrol, scancel, sinfo) and `wait` need.
# Nothing is written to /etc/slurm; the configuration, state, spool, pid and log files all live
# in STATE_DIR. Logs are in STATE_DIR/log/.
#
# Exit status:
#   0    success
#   1    failure (for `wait`: the job ended in a state other than COMPLETED)
#   2    usage error (including `wait` without SLURM_CONF in the environment)
#   77   `start` only: Slurm cannot be started in this environment (not root, packages not
#        installable, daemons do not come up). Anything already started has been stopped again;
#        the caller should skip its Slurm tests. SLURM_LOCAL_REQUIRE=1 turns this into status 1.
#   124  `wait` only: the job was still queued or running after TIMEOUT_S
#
# Environment:
#   SLURM_LOCAL_START_TIMEOUT  seconds `start` waits for the node to become idle (default 60)
#   SLURM_LOCAL_REQUIRE        if 1, a Slurm that cannot start is a failure (1), not a skip (77)
#   SLURM_LOCAL_PORT           first TCP port tried for slurmctld (default 6817); slurmd gets the
#                              next free port above it

set -euo pipefail

# The daemons live in sbin, which is not always on PATH.
PATH="$PATH:/usr/local/sbin:/usr/sbin:/sbin"

readonly PROG="slurm_local"
readonly EXIT_SKIP=77
readonly EXIT_TIMEOUT=124
readonly NODE_ADDR="127.0.0.1"
readonly MUNGE_SOCKET="/run/munge/munge.socket.2"
readonly MUNGE_KEY="/etc/munge/munge.key"

log() { printf '%s: %s\n' "$PROG" "$*" >&2; }
die() { log "error: $*"; exit 1; }
usage_error() { log "error: $*"; exit 2; }
usage() {
    cat >&2 <<'EOF'
usage: slurm_local.sh start STATE_DIR
       slurm_local.sh stop STATE_DIR
       slurm_local.sh wait JOBID [TIMEOUT_S]
EOF
    exit 2
}

# ---------------------------------------------------------------------------------------------
# Process helpers. Daemons are only ever signalled after checking that the pid still belongs to
# the expected program, so a stale pid file cannot make us kill an unrelated process.
# ---------------------------------------------------------------------------------------------

# alive PID: the process exists and is not a zombie.
alive() {
    local stat
    [[ -n "$1" && -r "/proc/$1/stat" ]] || return 1
    { read -r stat <"/proc/$1/stat"; } 2>/dev/null || return 1
    stat=${stat##*) }
    [[ "${stat%% *}" != "Z" ]]
}

# is_prog PID NAME [ARG]: PID is alive, runs program NAME and, if given, has ARG on its command line.
is_prog() {
    local pid=$1 name=$2 arg=${3:-} comm
    alive "$pid" || return 1
    { read -r comm <"/proc/$pid/comm"; } 2>/dev/null || return 1
    [[ "$comm" == "$name" ]] || return 1
    [[ -z "$arg" ]] && return 0
    grep -qzxF -- "$arg" "/proc/$pid/cmdline" 2>/dev/null
}

# read_pid FILE: print the pid stored in FILE (empty if there is none).
read_pid() {
    local pid=""
    if [[ -r "$1" ]]; then read -r pid <"$1" 2>/dev/null || true; fi
    [[ "$pid" =~ ^[0-9]+$ ]] && printf '%s' "$pid"
    return 0
}

# terminate PID [TIMEOUT_S]: SIGTERM, wait up to TIMEOUT_S (default 15), then SIGKILL.
# TIMEOUT_S=0 sends SIGKILL straight away.
terminate() {
    local pid=$1 timeout=${2:-15} i
    alive "$pid" || return 0
    if ((timeout > 0)); then
        kill -TERM "$pid" 2>/dev/null || return 0
        for ((i = 0; i < timeout * 10; i++)); do
            alive "$pid" || return 0
            sleep 0.1
        done
        log "pid $pid did not exit after SIGTERM within ${timeout}s; sending SIGKILL"
    fi
    kill -KILL "$pid" 2>/dev/null || true
    for ((i = 0; i < 50; i++)); do
        alive "$pid" || return 0
        sleep 0.1
    done
    log "warning: pid $pid is still alive after SIGKILL"
}

# port_in_use PORT: something accepts TCP connections on 127.0.0.1:PORT.
port_in_use() {
    (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null
}

# free_port FROM: print the first port >= FROM that nothing listens on.
free_port() {
    local port=$1
    while port_in_use "$port"; do
        port=$((port + 1))
        ((port < 65536)) || return 1
    done
    printf '%s' "$port"
}

# ---------------------------------------------------------------------------------------------
# State directory layout
# ---------------------------------------------------------------------------------------------

set_paths() {
    [[ -n "$1" ]] || usage
    STATE_DIR=$(realpath -m -- "$1")
    # slurm.conf has no quoting for paths, so refuse anything that would split a value.
    [[ "$STATE_DIR" =~ ^[A-Za-z0-9/._+-]+$ ]] ||
        usage_error "STATE_DIR must consist of [A-Za-z0-9/._+-] only: $STATE_DIR"
    CONF="$STATE_DIR/slurm.conf"
    ENV_FILE="$STATE_DIR/env.sh"
    RUN_DIR="$STATE_DIR/run"
    LOG_DIR="$STATE_DIR/log"
    CTLD_PID_FILE="$RUN_DIR/slurmctld.pid"
    SLURMD_PID_FILE="$RUN_DIR/slurmd.pid"
    # Written by this script (not by munged) only when it started munged itself.
    MUNGED_OWNED_FILE="$RUN_DIR/munged.pid"
    # Every slurmd/slurmstepd started for STATE_DIR carries this in its environment.
    INSTANCE_MARK="SLURM_LOCAL_INSTANCE=$STATE_DIR"
}

# ---------------------------------------------------------------------------------------------
# stop
# ---------------------------------------------------------------------------------------------

# cancel_jobs: cancel every job of this private cluster and wait (bounded) until none runs, so
# that no job processes outlive slurmd.
cancel_jobs() {
    local ids i
    [[ -r "$CONF" ]] || return 0
    is_prog "$(read_pid "$CTLD_PID_FILE")" slurmctld "$CONF" || return 0
    export SLURM_CONF="$CONF"
    ids=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u) || return 0
    [[ -n "$ids" ]] || return 0
    # shellcheck disable=SC2086  # one word per job id
    timeout 10 scancel $ids 2>/dev/null || true
    for ((i = 0; i < 150; i++)); do
        [[ -z "$(timeout 10 squeue -h -t R,CG,S -o %A 2>/dev/null)" ]] && return 0
        sleep 0.1
    done
    log "warning: jobs still running 15s after scancel"
}

# marked_pids LINE [NAME]: pids of live processes (named NAME, if given) whose environment
# contains the exact entry LINE.
marked_pids() {
    local f pid comm
    for f in $(grep -lzxF -- "$1" /proc/[0-9]*/environ 2>/dev/null || true); do
        pid=${f#/proc/}
        pid=${pid%/environ}
        if [[ -n "${2:-}" ]]; then
            { read -r comm <"/proc/$pid/comm"; } 2>/dev/null || continue
            [[ "$comm" == "$2" ]] || continue
        fi
        alive "$pid" && printf '%s\n' "$pid"
    done
    return 0
}

# stray_job_pids: processes of jobs of this cluster (Slurm sets SLURM_CONF and SLURM_JOB_ID in
# every job's environment).
stray_job_pids() {
    local pid
    for pid in $(marked_pids "SLURM_CONF=$CONF"); do
        [[ "$pid" != "$$" ]] || continue
        grep -qz '^SLURM_JOB_ID=' "/proc/$pid/environ" 2>/dev/null &&
            printf '%s\n' "$pid"
    done
    return 0
}

# conf_pids NAME: pids of live NAME processes started with `-f $CONF` (finds daemons of this
# STATE_DIR even if their pid files are gone).
conf_pids() {
    local f pid
    for f in $(grep -lzxF -- "$CONF" /proc/[0-9]*/cmdline 2>/dev/null || true); do
        pid=${f#/proc/}
        pid=${pid%/cmdline}
        is_prog "$pid" "$1" "$CONF" && printf '%s\n' "$pid"
    done
    return 0
}

do_stop() {
    local pid
    cancel_jobs
    for pid in $(read_pid "$SLURMD_PID_FILE") $(conf_pids slurmd); do
        is_prog "$pid" slurmd "$CONF" && terminate "$pid"
    done
    for pid in $(read_pid "$CTLD_PID_FILE") $(conf_pids slurmctld); do
        is_prog "$pid" slurmctld "$CONF" && terminate "$pid"
    done
    # Job processes and job steps whose slurmd was killed (e.g. together with an aborted test) are
    # not cleaned up by anybody else. An orphaned slurmstepd ignores SIGTERM.
    for pid in $(stray_job_pids); do
        terminate "$pid" 2
    done
    for pid in $(marked_pids "$INSTANCE_MARK" slurmstepd); do
        terminate "$pid" 0
    done
    pid=$(read_pid "$MUNGED_OWNED_FILE")
    if [[ -n "$pid" ]] && is_prog "$pid" munged; then
        terminate "$pid"
    fi
    rm -f "$SLURMD_PID_FILE" "$CTLD_PID_FILE" "$MUNGED_OWNED_FILE"
}

cmd_stop() {
    [[ $# -eq 1 ]] || usage
    set_paths "$1"
    [[ -d "$STATE_DIR" ]] || return 0
    do_stop
    log "stopped ($STATE_DIR)"
}

# ---------------------------------------------------------------------------------------------
# start
# ---------------------------------------------------------------------------------------------

START_OK=0

# unavailable REASON...: report that Slurm cannot run here and exit with EXIT_SKIP (or 1 under
# SLURM_LOCAL_REQUIRE=1).
unavailable() {
    if [[ "${SLURM_LOCAL_REQUIRE:-0}" == "1" ]]; then
        log "error: Slurm cannot be started here: $*"
        exit 1
    fi
    log "SKIP: Slurm cannot be started here: $*"
    exit "$EXIT_SKIP"
}

# skip REASON...: show the daemon logs, undo a partial start and give up (see unavailable).
skip() {
    local f
    for f in slurmctld slurmd munged; do
        if [[ -s "$LOG_DIR/$f.log" ]]; then
            log "last lines of $LOG_DIR/$f.log:"
            # Leave out the harmless complaints about the optional PMIx library.
            grep -v -e 'pmix' -e 'MPI: Cannot create context' "$LOG_DIR/$f.log" |
                tail -n 10 | sed 's/^/    /' >&2
        fi
    done
    do_stop >/dev/null 2>&1 || true
    START_OK=1 # the partial start is cleaned up; keep the EXIT trap from doing it again
    unavailable "$@"
}

# log_errors NAME: the last few error lines of daemon NAME's log, on one line (PMIx noise excluded).
log_errors() {
    local f="$LOG_DIR/$1.log"
    [[ -r "$f" ]] || return 0
    grep 'error:' "$f" | grep -v -e 'pmix' -e 'MPI: Cannot create context' |
        tail -n 3 | sed 's/^\[[^]]*\] //' | paste -sd ';' - || true
}

# daemon_failed NAME WHAT: skip because daemon NAME failed to start or died.
daemon_failed() {
    local msg
    msg=$(log_errors "$1")
    if [[ -z "$msg" && -r "$LOG_DIR/$1.start.log" ]]; then
        msg=$(tail -n 3 "$LOG_DIR/$1.start.log" | paste -sd ';' -)
    fi
    skip "$1 $2${msg:+: $msg}"
}

# On an unexpected error in the middle of `start`, do not leave half a cluster running.
start_cleanup() {
    local rc=$?
    if [[ "$START_OK" != 1 ]]; then
        log "start failed (status $rc); stopping what was started"
        do_stop >/dev/null 2>&1 || true
    fi
}

ensure_packages() {
    local apt_log="$LOG_DIR/apt.log" missing="" c
    for c in slurmctld slurmd sbatch squeue scontrol sinfo scancel munged munge unmunge; do
        command -v "$c" >/dev/null 2>&1 || missing+=" $c"
    done
    [[ -z "$missing" ]] && return 0
    command -v apt-get >/dev/null 2>&1 || skip "missing$missing and no apt-get to install them"
    log "installing slurm-wlm and munge (missing:$missing)"
    local apt_install=(env DEBIAN_FRONTEND=noninteractive apt-get install -y
        --no-install-recommends slurm-wlm munge)
    if ! "${apt_install[@]}" >"$apt_log" 2>&1; then
        log "apt-get install failed; retrying after apt-get update"
        { apt-get update && "${apt_install[@]}"; } >>"$apt_log" 2>&1 ||
            { tail -n 5 "$apt_log" >&2; skip "apt-get install slurm-wlm munge failed (see $apt_log)"; }
    fi
    for c in slurmctld slurmd sbatch munged; do
        command -v "$c" >/dev/null 2>&1 || skip "$c still missing after installing slurm-wlm munge"
    done
}

munge_works() {
    local cred
    cred=$(timeout 5 munge -n -S "$MUNGE_SOCKET" 2>/dev/null) || return 1
    timeout 5 unmunge -S "$MUNGE_SOCKET" <<<"$cred" >/dev/null 2>&1
}

# ensure_munge: reuse a working munged, otherwise start one (and remember that we own it).
ensure_munge() {
    local i pid d
    if munge_works; then
        log "using the munged that is already running"
        return 0
    fi
    getent passwd munge >/dev/null || skip "user 'munge' does not exist"
    mkdir -p /run/munge
    chown munge:munge /run/munge
    for d in /var/lib/munge /var/log/munge "${MUNGE_KEY%/*}"; do
        if [[ ! -d "$d" ]]; then
            mkdir -p "$d"
            chown munge:munge "$d"
            chmod 0700 "$d"
        fi
    done
    # An existing key is left alone: munged itself reports a key it cannot use.
    if [[ ! -s "$MUNGE_KEY" ]]; then
        log "creating $MUNGE_KEY"
        if ! mungekey --create --keyfile="$MUNGE_KEY" 2>/dev/null; then
            (umask 077 && dd if=/dev/urandom of="$MUNGE_KEY" bs=1024 count=1 status=none)
        fi
        chown munge:munge "$MUNGE_KEY"
        chmod 0400 "$MUNGE_KEY"
    fi
    # A socket or pid file left behind by a munged that died would make the new one refuse to start.
    pid=$(read_pid /run/munge/munged.pid)
    if ! is_prog "$pid" munged; then
        rm -f "$MUNGE_SOCKET" "$MUNGE_SOCKET.lock" /run/munge/munged.pid
    fi
    runuser -u munge -- munged --force >"$LOG_DIR/munged.start.log" 2>&1 ||
        skip "munged failed to start: $(tr '\n' ' ' <"$LOG_DIR/munged.start.log")"
    pid=$(read_pid /run/munge/munged.pid)
    if [[ -n "$pid" ]]; then printf "%s\n" "$pid" >"$MUNGED_OWNED_FILE"; fi
    for ((i = 0; i < 100; i++)); do
        munge_works && return 0
        sleep 0.1
    done
    skip "munged started but munge credentials cannot be created and decoded"
}

# node_hardware: the node description slurmd itself detects (CPUs, sockets, cores, threads,
# memory), so that the registered node matches slurm.conf and is not drained as invalid.
node_hardware() {
    local line
    line=$(slurmd -C 2>/dev/null | grep -m1 '^NodeName=') || line=""
    line=${line#NodeName=* }
    if [[ "$line" != *CPUs=* ]]; then
        line="CPUs=$(nproc)"
    fi
    printf '%s' "$line"
}

write_config() {
    local node=$1 hw=$2 ctld_port=$3 slurmd_port=$4
    cat >"$CONF" <<EOF
# Private single-node Slurm cluster written by slurm_local.sh; regenerated on every start.
ClusterName=localtest
SlurmctldHost=$node($NODE_ADDR)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge

StateSaveLocation=$STATE_DIR/state
SlurmdSpoolDir=$STATE_DIR/spool
SlurmctldPidFile=$CTLD_PID_FILE
SlurmdPidFile=$SLURMD_PID_FILE
SlurmctldLogFile=$LOG_DIR/slurmctld.log
SlurmdLogFile=$LOG_DIR/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info

# No cgroups: they are often unavailable or read-only in containers.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# No slurmdbd, hence no sacct. Final job states stay visible in scontrol for MinJobAge seconds,
# and every finished job is also appended to the job completion log.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$LOG_DIR/jobcomp.log
MinJobAge=3600

SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# Schedule batch jobs as soon as they become eligible (by default up to 3 s later).
SchedulerParameters=batch_sched_delay=0
MpiDefault=none
ReturnToService=2
# Reject jobs that exceed partition or node limits at submission instead of letting them pend.
EnforcePartLimits=ALL
# Trust the node description below rather than draining the node over small differences.
SlurmdParameters=config_overrides
# A job whose afterok dependency failed is cancelled instead of pending forever.
DependencyParameters=kill_invalid_depend
MailProg=/bin/true

NodeName=$node NodeAddr=$NODE_ADDR NodeHostname=$node $hw State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
    # Read from the directory of slurm.conf. slurmd initialises a cgroup plugin even though none of
    # the plugins above uses cgroups; the default (autodetect) makes slurmd fail where
    # /sys/fs/cgroup is not mounted, and on cgroup v2 it wants to talk to systemd. The v1 plugin
    # pointed at an empty directory is inert.
    mkdir -p "$STATE_DIR/cgroup"
    cat >"$STATE_DIR/cgroup.conf" <<EOF
# Written by slurm_local.sh; regenerated on every start.
CgroupPlugin=cgroup/v1
CgroupMountpoint=$STATE_DIR/cgroup
CgroupAutomount=no
EOF
    {
        echo "# Written by slurm_local.sh start: point Slurm client commands at the private cluster."
        printf 'export SLURM_CONF=%q\n' "$CONF"
        printf 'export SLURM_LOCAL_STATE_DIR=%q\n' "$STATE_DIR"
    } >"$ENV_FILE"
}

# wait_pid_file FILE NAME: wait (bounded) for daemon NAME to write FILE; print its pid.
wait_pid_file() {
    local i pid
    for ((i = 0; i < 100; i++)); do
        pid=$(read_pid "$1")
        if [[ -n "$pid" ]] && is_prog "$pid" "$2" "$CONF"; then
            printf '%s' "$pid"
            return 0
        fi
        sleep 0.1
    done
    return 1
}

cmd_start() {
    [[ $# -eq 1 ]] || usage
    set_paths "$1"
    local t0=$SECONDS timeout=${SLURM_LOCAL_START_TIMEOUT:-60}
    local node hw ctld_port slurmd_port state="" reason ctld_pid slurmd_pid

    [[ "$(id -u)" == 0 ]] || unavailable "must run as root"
    mkdir -p "$STATE_DIR" "$RUN_DIR" "$LOG_DIR"
    trap start_cleanup EXIT

    # Leftovers of an earlier run for the same STATE_DIR (e.g. a test that was killed).
    do_stop
    rm -rf "$STATE_DIR/state" "$STATE_DIR/spool"
    rm -f "$LOG_DIR"/*.log
    mkdir -p "$STATE_DIR/state" "$STATE_DIR/spool"

    ensure_packages
    ensure_munge

    node=$(uname -n)
    node=${node%%.*}
    [[ "$node" =~ ^[A-Za-z0-9][A-Za-z0-9_-]*$ ]] || node=localhost
    hw=$(node_hardware)
    ctld_port=$(free_port "${SLURM_LOCAL_PORT:-6817}") || skip "no free TCP port for slurmctld"
    slurmd_port=$(free_port $((ctld_port + 1))) || skip "no free TCP port for slurmd"
    write_config "$node" "$hw" "$ctld_port" "$slurmd_port"
    export SLURM_CONF="$CONF"

    env "$INSTANCE_MARK" slurmctld -f "$CONF" >"$LOG_DIR/slurmctld.start.log" 2>&1 ||
        daemon_failed slurmctld "exited with status $?"
    ctld_pid=$(wait_pid_file "$CTLD_PID_FILE" slurmctld) || daemon_failed slurmctld "did not stay up"
    env "$INSTANCE_MARK" slurmd -f "$CONF" -N "$node" >"$LOG_DIR/slurmd.start.log" 2>&1 ||
        daemon_failed slurmd "exited with status $?"
    slurmd_pid=$(wait_pid_file "$SLURMD_PID_FILE" slurmd) || daemon_failed slurmd "did not stay up"

    # The node registers as UNKNOWN/DOWN first and turns idle once slurmctld accepts it.
    while ((SECONDS - t0 < timeout)); do
        is_prog "$ctld_pid" slurmctld "$CONF" || daemon_failed slurmctld died
        is_prog "$slurmd_pid" slurmd "$CONF" || daemon_failed slurmd died
        state=$(timeout 10 sinfo -h -N -n "$node" -o %T 2>/dev/null | head -n1) || state=""
        [[ "$state" == idle ]] && break
        sleep 0.5
    done
    if [[ "$state" != idle ]]; then
        reason=$(timeout 10 sinfo -h -N -n "$node" -o %E 2>/dev/null | head -n1) || reason=""
        [[ "$reason" == none ]] && reason=""
        skip "node $node is '${state:-unreachable}'${reason:+ ($reason)}, not idle, after ${timeout}s"
    fi
    START_OK=1
    log "ready after $((SECONDS - t0))s: node $node ($hw) idle, slurmctld on port $ctld_port;" \
        "source $ENV_FILE"
}

# ---------------------------------------------------------------------------------------------
# wait
# ---------------------------------------------------------------------------------------------

# Job states in which a job is still queued or running.
readonly ACTIVE_STATES="PENDING|RUNNING|CONFIGURING|COMPLETING|SUSPENDED|STOPPED|REQUEUED|REQUEUE_HOLD|REQUEUE_FED|RESIZING|SIGNALING|STAGE_OUT|RESV_DEL_HOLD"

cmd_wait() {
    [[ $# -ge 1 && $# -le 2 ]] || usage
    local job=$1 timeout=${2:-600} t0=$SECONDS out records active="" last=""
    [[ "$job" =~ ^[0-9]+(_[0-9]+)?$ ]] || usage_error "not a job id: $job"
    [[ "$timeout" =~ ^[0-9]+$ ]] || usage_error "not a timeout in seconds: $timeout"
    [[ -n "${SLURM_CONF:-}" ]] || usage_error "SLURM_CONF is not set (source STATE_DIR/env.sh first)"

    while :; do
        # One record per job; for an array job one per task, plus one for the tasks not yet
        # started. Each becomes a line "JOBID STATE REASON".
        if out=$(timeout 15 scontrol -o show job "$job" 2>&1); then
            records=$(awk '{
                id = state = reason = ""
                for (i = 1; i <= NF; i++) {
                    if (id == "" && $i ~ /^JobId=/) id = substr($i, 7)
                    else if (state == "" && $i ~ /^JobState=/) state = substr($i, 10)
                    else if (reason == "" && $i ~ /^Reason=/) reason = substr($i, 8)
                }
                if (id != "" && state != "") print id, state, reason
            }' <<<"$out")
            active=$(awk -v re="^($ACTIVE_STATES)\$" '$2 ~ re' <<<"$records")
            last=$active
            if [[ -n "$records" && -z "$active" ]]; then
                awk '$2 != "COMPLETED" {print "    job " $1 ": " $2 " (reason " $3 ")"; bad = 1}
                     END {exit bad}' <<<"$records" >&2 && return 0
                log "job $job did not complete (see above)"
                return 1
            fi
            # Pending reasons that never clear up on this fixed single-node cluster.
            if grep -Eq ' (DependencyNeverSatisfied|PartitionConfig|BadConstraints|PartitionNodeLimit|PartitionTimeLimit)$' <<<"$active"; then
                log "job $job can never start:"
                # shellcheck disable=SC2001  # indents every line
                sed 's/^/    /' <<<"$active" >&2
                return 1
            fi
        elif [[ "$out" == *"Invalid job id"* ]]; then
            # Never submitted, or its record was purged MinJobAge seconds after it ended.
            die "job $job is unknown to slurmctld"
        else
            last=$out # slurmctld busy or unreachable: retry until the timeout
        fi
        if ((SECONDS - t0 >= timeout)); then
            log "timeout: job $job not finished after ${timeout}s:"
            # shellcheck disable=SC2001  # indents every line
            sed 's/^/    /' <<<"${last:-no answer from slurmctld}" >&2
            return "$EXIT_TIMEOUT"
        fi
        sleep 0.5
    done
}

# ---------------------------------------------------------------------------------------------

main() {
    [[ $# -ge 1 ]] || usage
    local cmd=$1
    shift
    case "$cmd" in
    start) cmd_start "$@" ;;
    stop) cmd_stop "$@" ;;
    wait) cmd_wait "$@" ;;
    -h | --help | help) usage ;;
    *) usage ;;
    esac
}

main "$@"
