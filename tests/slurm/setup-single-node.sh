#!/usr/bin/env bash
# A one-node Slurm on this machine, for the scale-out test (tests/slurm/scale-out.sh) or for
# trying the Slurm scripts of docs/ before a cluster: Debian's slurm-wlm and munge, the node on
# the loopback address, all its cores in one partition `local`, no accounting database.
# Run as root (it installs packages, writes /etc/slurm/slurm.conf and starts munged,
# slurmctld and slurmd); rerunning it restarts the daemons with a fresh configuration.
#
#   sudo tests/slurm/setup-single-node.sh
#   sinfo        # local* up infinite 1 idle <host>
set -euo pipefail

if [ "$(id -u)" -ne 0 ]; then
    echo "setup-single-node.sh: run it as root (it installs slurm-wlm and munge)" >&2
    exit 2
fi
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

host=$(hostname -s)
# The node's cores and memory as slurmd itself measures them.
cpus=$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p')
memory=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')

for daemon in slurmd slurmctld munged; do
    pkill -x "$daemon" 2>/dev/null || true
done
# Wait until the old daemons are gone: a new one would find their ports taken.
for _ in $(seq 50); do
    pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || pgrep -x munged >/dev/null \
        || break
    sleep 0.1
done

mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm /run/munge
cat > /etc/slurm/slurm.conf <<EOF
# Written by tests/slurm/setup-single-node.sh: one node on the loopback address.
ClusterName=cagecoopt
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
AuthType=auth/munge
# No cgroups on these machines: processes are tracked by their parent, tasks are not bound.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
ReturnToService=2
# Jobs of a test end within seconds: forget them quickly.
MinJobAge=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF

# munge's key comes with the package; make one if it did not.
if [ ! -s /etc/munge/munge.key ]; then
    mungekey --create --force >/dev/null 2>&1 || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge 2>/dev/null || true
chmod 0400 /etc/munge/munge.key
# munged runs as its own user, as the package's service does.
su -s /bin/sh munge -c "/usr/sbin/munged"
slurmctld
slurmd

# The node is up when sinfo says it is idle.
for _ in $(seq 100); do
    if sinfo -h -N -o '%t' 2>/dev/null | grep -q '^idle'; then
        sinfo
        exit 0
    fi
    sleep 0.2
done
echo "setup-single-node.sh: the node did not come up; /var/log/slurm/slurmctld.log and slurmd.log say why:" >&2
tail -n 20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
exit 1
