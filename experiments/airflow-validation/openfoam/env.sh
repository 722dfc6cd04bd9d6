# Sourced by setup.sh and run.sh: the environment Debian's OpenFOAM 1912 package needs.
# The package puts the binaries in /usr/bin and the libraries on the system path; the applications only
# need WM_PROJECT_DIR to find etc/controlDict. Its etc/bashrc (/usr/share/openfoam/etc/bashrc) also sets
# that, but prints errors because the package does not ship bin/foamEtcFile and bin/foamCleanPath, so
# only the variables are set here.
export WM_PROJECT=OpenFOAM
export WM_PROJECT_VERSION=v1912
export WM_PROJECT_DIR=/usr/share/openfoam
export FOAM_SIGFPE=true
# One core only: never run in parallel here.
export OMP_NUM_THREADS=1
