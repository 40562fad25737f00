#!/usr/bin/env bash
# A one-node Slurm cluster of its own, for the end-to-end test of job arrays.
#
#   cluster.sh available   exit 0 if slurmctld, slurmd, sbatch, squeue, sinfo and munged exist;
#                          else print what is missing (stderr) and exit 1.
#   cluster.sh start DIR   stop leftovers of an earlier cluster in DIR, start munged if no munged
#                          answers, write DIR/slurm.conf, start slurmctld and slurmd, wait until
#                          the node is idle; the last (and only) stdout line is
#                          `export SLURM_CONF=DIR/slurm.conf`. Diagnostics go to stderr.
#   cluster.sh stop DIR    cancel this cluster's jobs, stop slurmd, slurmctld (and munged if
#                          `start DIR` started it), by their pid files, waiting for them to exit.
#                          Safe to run twice, on a half-started DIR, or on a missing DIR.
#
# Tested with Debian 12's slurm-wlm 22.05 and munge 0.5.15, as root, without systemd or cgroups
# (see tests/slurm/README.md). Everything of the cluster lives in DIR: slurm.conf, state/, spool/,
# log/, the pid files and munged.pid (present only when this script started munged).
#
# Environment (optional):
#   LSC_SLURM_PORT            first port to try for slurmctld (slurmd gets the next); default 6917
#   LSC_SLURM_START_TIMEOUT   seconds to wait for the node to become idle; default 60
set -euo pipefail

# The daemons live in sbin, which a non-login shell may not have on PATH.
export PATH="$PATH:/usr/sbin:/sbin"

# Diagnostics go to stderr, with the milliseconds since this script started (EPOCHREALTIME is
# bash's clock, in seconds with 6 decimals; its decimal point depends on the locale).
T0=${EPOCHREALTIME//[!0-9]/}
ms_since() { echo $(((${EPOCHREALTIME//[!0-9]/} - $1) / 1000)); }
log() { echo "cluster.sh [+$(ms_since "$T0") ms]: $*" >&2; }
die() { log "$*"; exit 1; }

# ---------------------------------------------------------------------------------------------
# Processes by pid file
# ---------------------------------------------------------------------------------------------

# alive PID NAME: PID is a live process whose command name is NAME (guards against reused pids).
# A zombie is not alive: a daemon killed with SIGKILL stays one until init reaps it (slowly, in
# this sandbox), and kill -0 and /proc/PID/comm still succeed on it.
alive() {
    local pid=$1 name=$2 stat
    [[ $pid =~ ^[0-9]+$ ]] || return 1
    stat=$(cat "/proc/$pid/stat" 2>/dev/null) || return 1
    [[ $stat == "$pid ($name) "* ]] || return 1
    stat=${stat##*) }
    [[ ${stat%% *} != [ZX] ]]
}

# wait_gone PID NAME SECONDS: wait (polling every 0.2 s) until PID is no longer NAME.
wait_gone() {
    local pid=$1 name=$2 secs=$3 i
    for ((i = 0; i < secs * 5; i++)); do
        alive "$pid" "$name" || return 0
        sleep 0.2
    done
    ! alive "$pid" "$name"
}

# stop_pidfile FILE NAME: SIGTERM the process in FILE if it is NAME, wait up to 30 s, then
# SIGKILL it; remove FILE.
stop_pidfile() {
    local file=$1 name=$2 pid
    [[ -f $file ]] || return 0
    pid=$(tr -dc '0-9' 2>/dev/null <"$file" || true)
    if alive "$pid" "$name"; then
        log "stopping $name (pid $pid)"
        kill -TERM "$pid" 2>/dev/null || true
        if ! wait_gone "$pid" "$name" 30; then
            log "$name (pid $pid) ignored SIGTERM for 30 s: SIGKILL"
            kill -KILL "$pid" 2>/dev/null || true
            wait_gone "$pid" "$name" 5 || log "$name (pid $pid) is still alive"
        fi
    fi
    rm -f "$file"
}

# Job processes of this cluster that outlived their daemons: slurmstepd keeps the slurmd log
# (DIR/log/slurmd.log) open, and jobs carry SLURM_CONF=DIR/slurm.conf in their environment
# (the test sets it for sbatch). Kill those; never anything else.
kill_orphans() {
    local dir=$1 p pid comm env fds
    for p in /proc/[0-9]*; do
        pid=${p#/proc/}
        [[ $pid == "$$" || $pid == "$BASHPID" ]] && continue
        comm=$(cat "$p/comm" 2>/dev/null) || continue
        if [[ $comm == slurmstepd ]]; then
            # (No `ls | grep -q`: with pipefail, ls killed by SIGPIPE would fail the test.)
            fds=$(ls -l "$p/fd" 2>/dev/null || true)
            if [[ $fds == *" -> $dir/log/"* ]]; then
                log "killing leftover slurmstepd (pid $pid)"
                kill -KILL "$pid" 2>/dev/null || true
            fi
        elif env=$(tr '\0' '\n' 2>/dev/null <"$p/environ") &&
            grep -qxF -- "SLURM_CONF=$dir/slurm.conf" <<<"$env" &&
            grep -q '^SLURM_JOB_ID=' <<<"$env"; then
            log "killing leftover job process $comm (pid $pid)"
            kill -KILL "$pid" 2>/dev/null || true
        fi
    done
}

# ---------------------------------------------------------------------------------------------
# munge
# ---------------------------------------------------------------------------------------------

# A munged answers on the default socket (/run/munge/munge.socket.2), which Slurm uses. A munged
# killed with SIGKILL leaves its socket and pid file behind, and the munge client retries on such
# a socket for seconds: skip the probe when the pid file names no live munged, and bound it.
munge_ok() {
    local pid
    [[ -S /run/munge/munge.socket.2 ]] || return 1
    if [[ -f /run/munge/munged.pid ]]; then
        pid=$(tr -dc '0-9' </run/munge/munged.pid 2>/dev/null || true)
        alive "$pid" munged || return 1
    fi
    timeout 3 munge -n 2>/dev/null | timeout 3 unmunge >/dev/null 2>&1
}

# Start munged unless one answers; record its pid in DIR/munged.pid only if we started it.
ensure_munged() {
    local dir=$1 i pid
    if munge_ok; then
        log "munged is already running: using it"
        return 0
    fi
    if [[ ! -f /etc/munge/munge.key ]]; then
        log "creating /etc/munge/munge.key (mungekey -c)"
        mkdir -p /etc/munge
        mungekey -c
    fi
    # munged insists on its key and directories belonging to its user and not being open to others.
    chown munge:munge /etc/munge /etc/munge/munge.key
    chmod 0700 /etc/munge
    chmod 0600 /etc/munge/munge.key
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    chmod 0755 /run/munge
    # A munged killed with SIGKILL leaves its socket and pid file behind; --force removes them.
    # Run it as the munge user (like its systemd unit); as root only if that is impossible.
    if ! runuser -u munge -- munged --force 2>/dev/null; then
        log "munged as user munge failed: starting it as root"
        munged --force
    fi
    for ((i = 0; i < 50; i++)); do
        munge_ok && break
        sleep 0.2
    done
    munge_ok || die "munged does not answer (see /var/log/munge/munged.log)"
    pid=$(tr -dc '0-9' </run/munge/munged.pid 2>/dev/null || true)
    alive "$pid" munged || die "munged answers but /run/munge/munged.pid does not name it"
    echo "$pid" >"$dir/munged.pid"
    log "started munged (pid $pid)"
}

# ---------------------------------------------------------------------------------------------
# Ports
# ---------------------------------------------------------------------------------------------

# port_busy PORT: something listens on TCP PORT (connect to the loopback succeeds).
port_busy() { (: <"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

# Print "CTLD_PORT SLURMD_PORT": the first free pair from LSC_SLURM_PORT (6917) upwards, in steps
# of 2, so a system Slurm (6817/6818) or a second test cluster does not clash.
pick_ports() {
    local p=${LSC_SLURM_PORT:-6917} i
    for ((i = 0; i < 50; i++, p += 2)); do
        if ! port_busy "$p" && ! port_busy $((p + 1)); then
            echo "$p $((p + 1))"
            return 0
        fi
    done
    die "no free pair of ports from ${LSC_SLURM_PORT:-6917} to $p"
}

# ---------------------------------------------------------------------------------------------
# Commands
# ---------------------------------------------------------------------------------------------

cmd_available() {
    local missing=() c
    for c in slurmctld slurmd sbatch squeue sinfo munged; do
        command -v "$c" >/dev/null 2>&1 || missing+=("$c")
    done
    if ((${#missing[@]})); then
        echo "missing: ${missing[*]} (apt-get install slurm-wlm munge)" >&2
        return 1
    fi
}

cmd_stop() {
    local dir=$1 ids i pid spid
    [[ -d $dir ]] || return 0
    export SLURM_CONF="$dir/slurm.conf"
    # Cancel the jobs first, so that slurmd's steps end cleanly rather than being orphaned
    # (without a live slurmd they cannot end: kill_orphans below takes care of them).
    pid=$(tr -dc '0-9' 2>/dev/null <"$dir/slurmctld.pid" || true)
    spid=$(tr -dc '0-9' 2>/dev/null <"$dir/slurmd.pid" || true)
    if [[ -f $SLURM_CONF ]] && alive "$pid" slurmctld && alive "$spid" slurmd; then
        ids=$(timeout 10 squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ' || true)
        if [[ -n ${ids// /} ]]; then
            log "cancelling jobs: $ids"
            # shellcheck disable=SC2086
            timeout 10 scancel $ids 2>/dev/null || true
            for ((i = 0; i < 50; i++)); do
                [[ -z $(timeout 5 squeue -h -o %A 2>/dev/null || true) ]] && break
                sleep 0.2
            done
        fi
    fi
    stop_pidfile "$dir/slurmd.pid" slurmd
    stop_pidfile "$dir/slurmctld.pid" slurmctld
    kill_orphans "$dir"
    stop_pidfile "$dir/munged.pid" munged
}

cmd_start() {
    local dir=$1 host cpus mem_total headroom mem ports ctld_port slurmd_port timeout deadline f out
    cmd_available || exit 1
    [[ $(id -u) == 0 ]] || die "must run as root (SlurmUser=root, SlurmdUser=root)"
    timeout=${LSC_SLURM_START_TIMEOUT:-60}
    mkdir -p "$dir"
    dir=$(cd "$dir" && pwd -P)
    export SLURM_CONF="$dir/slurm.conf"

    # A second start, or a DIR left by a killed run: stop whatever it still runs, then start
    # from a clean state (no jobs recovered from state/).
    if compgen -G "$dir/*.pid" >/dev/null; then
        log "stopping the leftovers in $dir"
        cmd_stop "$dir"
    fi
    rm -rf "$dir/state" "$dir/spool"
    mkdir -p "$dir/state" "$dir/spool" "$dir/log"
    # The logs of the previous start are kept as *.log.old.
    for f in "$dir"/log/*.log; do
        [[ -f $f ]] && mv -f "$f" "$f.old"
    done

    ensure_munged "$dir"

    # slurmd names itself by the short host name; the node is reached over the loopback.
    host=$(hostname)
    host=${host%%.*}
    cpus=$(nproc)
    # RealMemory must not exceed what slurmd measures (else the node is drained as
    # "Low RealMemory"): the total less 10 % (at least 512 MB; half on a tiny machine).
    if command -v free >/dev/null; then
        mem_total=$(free -m | awk '/^Mem:/ { print $2 }')
    else
        mem_total=$(awk '/^MemTotal:/ { print int($2 / 1024) }' /proc/meminfo)
    fi
    headroom=$((mem_total / 10 > 512 ? mem_total / 10 : 512))
    mem=$((mem_total > 2 * headroom ? mem_total - headroom : mem_total / 2))
    ports=$(pick_ports)
    read -r ctld_port slurmd_port <<<"$ports"

    cat >"$SLURM_CONF" <<EOF
# Written by tests/slurm/cluster.sh: a one-node cluster for tests; do not edit.
ClusterName=lsc-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MailProg=/bin/true
ReturnToService=2
SlurmctldTimeout=10
SlurmdTimeout=30
KillWait=5
# Finished jobs stay visible (scontrol show job: JobState, ExitCode) for 300 s; no accounting.
MinJobAge=300
# Batch jobs may be requeued (scontrol requeue); this is Slurm's default, stated for the test.
JobRequeue=1
# A requeued job waits cred_expire seconds (default 120) before it may start again, and then
# waits for a scheduling pass (default every 60 s, backfill every 30 s): make both short.
AuthInfo=cred_expire=10
SchedulerParameters=bf_interval=2,sched_interval=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    log "wrote $SLURM_CONF (node $host, $cpus CPUs, ${mem} MB, ports $ctld_port/$slurmd_port)"

    # On any failure from here on: show the logs, stop what was started, fail.
    fail() {
        log "$*"
        for f in "$dir/log/slurmctld.log" "$dir/log/slurmd.log"; do
            [[ -f $f ]] && { log "--- tail of $f"; tail -n 20 "$f" >&2; }
        done
        cmd_stop "$dir"
        exit 1
    }

    # One deadline for both waits below (bash's SECONDS counts whole seconds).
    deadline=$((SECONDS + timeout))
    slurmctld -f "$SLURM_CONF" || fail "slurmctld -f $SLURM_CONF failed"
    # Wait for the controller to answer before starting slurmd, so slurmd registers at once.
    while :; do
        out=$(timeout 5 scontrol ping 2>/dev/null || true)
        [[ $out == *"is UP"* ]] && break
        ((SECONDS < deadline)) || fail "slurmctld does not answer after ${timeout} s"
        sleep 0.2
    done
    slurmd -f "$SLURM_CONF" || fail "slurmd -f $SLURM_CONF failed"
    while :; do
        out=$(timeout 5 sinfo -h -N -n "$host" -o %T 2>/dev/null || true)
        [[ $out == idle ]] && break
        ((SECONDS < deadline)) || fail "node $host is '${out}', not idle, after ${timeout} s"
        sleep 0.2
    done
    log "node $host is idle"
    echo "export SLURM_CONF=$SLURM_CONF"
}

usage() { die "usage: cluster.sh available | start DIR | stop DIR"; }

case "${1:-}" in
available) [[ $# == 1 ]] || usage; cmd_available ;;
start) [[ $# == 2 ]] || usage; cmd_start "$2" ;;
stop)
    [[ $# == 2 ]] || usage
    [[ -d $2 ]] || exit 0
    cmd_stop "$(cd "$2" && pwd -P)"
    ;;
*) usage ;;
esac
