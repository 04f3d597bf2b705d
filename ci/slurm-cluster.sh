#!/usr/bin/env bash
# A one-node Slurm cluster for tests: `start STATE_DIR` installs Debian's
# slurm-wlm and munge when missing, writes a single-node slurm.conf into
# STATE_DIR, and starts munged, slurmctld and slurmd (each one this script
# started is recorded, so that `stop STATE_DIR` stops only those). Clients
# find the cluster with `export SLURM_CONF=STATE_DIR/slurm.conf`.
#
# MaxArraySize is kept small (3) on purpose, so that `cargo xtask slurm` has
# to split its job arrays.
set -euo pipefail

command=${1:?usage: slurm-cluster.sh start|stop STATE_DIR}
state=$(realpath -m "${2:?usage: slurm-cluster.sh start|stop STATE_DIR}")

stop() {
    if [[ -f $state/started ]]; then
        while read -r name pidfile; do
            if [[ -f $pidfile ]]; then
                kill "$(cat "$pidfile")" 2>/dev/null || true
            fi
            echo "stopped $name"
        done < "$state/started"
        rm -f "$state/started"
    fi
}

if [[ $command == stop ]]; then
    stop
    exit 0
fi
[[ $command == start ]] || { echo "unknown command $command: start or stop" >&2; exit 2; }

if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null \
    || ! command -v sbatch >/dev/null || ! command -v munged >/dev/null; then
    echo "installing slurm-wlm and munge with apt-get"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
fi

mkdir -p "$state"/{spool,ctld,log,munge}
: > "$state/started"
host=$(hostname -s)
cpus=$(nproc)
memory=$(awk '/MemTotal/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)

# munge: the Debian package makes a key; make one if it did not.
if [[ ! -s /etc/munge/munge.key ]]; then
    mkdir -p /etc/munge
    mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 600 /etc/munge/munge.key
fi
socket=/run/munge/munge.socket.2
if ! munge -n -S "$socket" >/dev/null 2>&1; then
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge /etc/munge 2>/dev/null || true
    if id munge >/dev/null 2>&1; then
        runuser -u munge -- munged --pid-file=/run/munge/munged.pid
    else
        munged --force --pid-file=/run/munge/munged.pid
    fi
    echo "munged /run/munge/munged.pid" >> "$state/started"
    for _ in $(seq 50); do munge -n >/dev/null 2>&1 && break; sleep 0.1; done
fi

cat > "$state/slurm.conf" <<CONF
ClusterName=pursuit-ci
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MaxArraySize=3
InactiveLimit=0
KillWait=5
MinJobAge=600
NodeName=$host CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$state/slurm.conf

slurmctld -c -f "$SLURM_CONF"
echo "slurmctld $state/slurmctld.pid" >> "$state/started"
slurmd -f "$SLURM_CONF"
echo "slurmd $state/slurmd.pid" >> "$state/started"

for _ in $(seq 100); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
        echo "slurm is up: $(sinfo -h -o '%N %c CPUs, %T')"
        exit 0
    fi
    sleep 0.2
done
echo "the Slurm node did not come up; the logs:" >&2
tail -n 20 "$state"/log/*.log >&2 || true
stop
exit 1
