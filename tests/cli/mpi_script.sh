# Sourced by the MPI test scripts (test_study.sh, test_shared_sweep.sh): their arguments SPHX [MPIRUN], a
# temporary directory removed on exit, fail(), and OpenMPI's switches to run as root and oversubscribe
# (CI runs as root on two cores).
sphx=$1
mpirun=${2:-mpirun}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "$(basename "$0" .sh): $*" >&2; exit 1; }
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
