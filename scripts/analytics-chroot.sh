#!/usr/bin/env bash
# Builds and tests the `analytics` cargo feature against GStreamer 1.26 (Debian 13's own
# packages) in a Debian 13 (trixie) chroot, because Debian 12 ships GStreamer 1.22 and no
# libgstanalytics-1.0.
#
#   scripts/analytics-chroot.sh                 # clippy + every test, with --features analytics
#   scripts/analytics-chroot.sh -- CMD ARGS...  # any command inside the chroot, in the repository
#   scripts/analytics-chroot.sh --create-only   # only make sure the chroot exists
#   scripts/analytics-chroot.sh --ci            # what .ci/run runs: clippy, the unit tests and
#                                               # the analytics and element tests
#
# What it does, as root:
# 1. Creates the chroot once with debootstrap (about 5 minutes and 2.2 GB here), in
#    $SPARSETRACK_CHROOT (default /var/tmp/sparsetrack-trixie). /var/tmp because it survives
#    reboots, is shared by every clone and worktree on the machine (so it is made once), and is
#    outside the repository: `cargo clean` or `git clean` can never walk into it, and it never
#    holds the bind mounts of step 2 after the script ends. A stamp file records the package
#    list; when it matches, creation is skipped (a second run starts at once).
# 2. In a private mount namespace (unshare -m, so the mounts vanish when the script exits,
#    however it exits), bind-mounts the repository, ~/.rustup (read-only) and ~/.cargo at the
#    same paths inside: the chroot cannot download a toolchain, and Debian 13's rustc is too
#    old for the gstreamer crates 0.25. The crates are fetched on the host first
#    (`cargo fetch --locked`), so the build inside runs offline.
# 3. Runs the command inside with its own cargo target directory (the system libraries differ
#    from the host's): /var/cache/sparsetrack-target inside the chroot, so that every clone and
#    CI run on the machine reuses the compiled dependencies (a cold build takes about 5 minutes
#    on 2 cores, a warm one about 1).
set -euo pipefail

CHROOT=${SPARSETRACK_CHROOT:-/var/tmp/sparsetrack-trixie}
MIRROR=${SPARSETRACK_DEBIAN_MIRROR:-http://deb.debian.org/debian}
# Debian 13's own GStreamer 1.26: the development packages (plugins-bad's ships
# libgstanalytics-1.0) and the same plugins as scripts/setup.sh installs on the host, so that the
# whole test suite runs against 1.26 (objectdetectionoverlay is in plugins-bad, cvtracker in opencv)
PACKAGES=(
  build-essential pkg-config ca-certificates
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstreamer-plugins-bad1.0-dev
  gstreamer1.0-tools gstreamer1.0-plugins-base gstreamer1.0-plugins-good
  gstreamer1.0-plugins-bad gstreamer1.0-plugins-ugly gstreamer1.0-libav
  gstreamer1.0-opencv fonts-dejavu-core
)
STAMP="$CHROOT/.sparsetrack-ready"
REPO=$(cd "$(dirname "$0")/.." && pwd)
RUSTUP_DIR=${RUSTUP_HOME:-$HOME/.rustup}
CARGO_DIR=${CARGO_HOME:-$HOME/.cargo}

log() { echo "analytics-chroot: $*" >&2; }

case "${1:-}" in
-h|--help)
  echo "usage: scripts/analytics-chroot.sh [--create-only | --ci | -- COMMAND ARGS...]"
  echo "  tests the analytics feature against GStreamer 1.26 in a Debian 13 chroot (as root);"
  echo "  no argument: clippy and every test with --features analytics"
  exit 0
  ;;
esac

if [ "$(id -u)" -ne 0 ]; then
  exec sudo -E "$0" "$@"
fi

create_chroot() {
  local want
  want="trixie ${PACKAGES[*]}"
  if [ -f "$STAMP" ] && [ "$(cat "$STAMP")" = "$want" ]; then
    log "reusing $CHROOT"
    return
  fi
  if ! command -v debootstrap >/dev/null; then
    log "installing debootstrap on the host"
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap >/dev/null
  fi
  local start=$SECONDS
  if [ ! -x "$CHROOT/usr/bin/apt-get" ]; then
    log "creating a Debian 13 chroot in $CHROOT (once; about 5 minutes)"
    rm -rf "$CHROOT"
    mkdir -p "$(dirname "$CHROOT")"
    rm -rf "$CHROOT.partial"
    debootstrap --variant=minbase trixie "$CHROOT.partial" "$MIRROR" >&2
    mv "$CHROOT.partial" "$CHROOT"
  fi
  log "installing GStreamer 1.26 development packages in the chroot"
  cp /etc/resolv.conf "$CHROOT/etc/resolv.conf"
  in_namespace chroot "$CHROOT" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin \
    DEBIAN_FRONTEND=noninteractive \
    sh -c "apt-get update -q && apt-get install -y -q --no-install-recommends ${PACKAGES[*]} && apt-get clean" >&2
  echo "$want" >"$STAMP"
  log "chroot ready in $((SECONDS - start)) s, $(du -sh "$CHROOT" | cut -f1)"
}

# Runs "$@" with /proc and /dev mounted in the chroot, in a private mount namespace.
in_namespace() {
  unshare --mount --propagation private -- bash -euc '
    c=$1; shift
    mount -t proc proc "$c/proc"
    mount --rbind /dev "$c/dev"
    exec "$@"' _ "$CHROOT" "$@"
}

run_inside() {
  log "fetching crates on the host (the chroot builds offline)"
  (cd "$REPO" && cargo fetch --locked >/dev/null)
  log "running in the chroot: $*"
  unshare --mount --propagation private -- bash -euc '
    c=$1 repo=$2 rustup=$3 cargo=$4; shift 4
    mount -t proc proc "$c/proc"
    mount --rbind /dev "$c/dev"
    for d in "$repo" "$rustup" "$cargo"; do
      mkdir -p "$c$d"
      mount --bind "$d" "$c$d"
    done
    mount -o remount,bind,ro "$c$rustup"
    exec chroot "$c" /usr/bin/env -i \
      HOME="$HOME" PATH="$cargo/bin:/usr/bin:/bin" RUSTUP_HOME="$rustup" CARGO_HOME="$cargo" \
      CARGO_TARGET_DIR=/var/cache/sparsetrack-target CARGO_NET_OFFLINE=true TERM=dumb \
      bash -euc "cd \"\$0\" && exec \"\$@\"" "$repo" "$@"' \
    _ "$CHROOT" "$REPO" "$RUSTUP_DIR" "$CARGO_DIR" "$@"
}

case "${1:-}" in
--create-only)
  create_chroot
  ;;
--)
  shift
  create_chroot
  run_inside "$@"
  ;;
"")
  create_chroot
  start=$SECONDS
  run_inside sh -c 'pkg-config --modversion gstreamer-analytics-1.0 |
      sed "s/^/GStreamer analytics /" &&
    cargo clippy --release --all-targets --features analytics,fault-injection -- -D warnings &&
    cargo test --release --features analytics,fault-injection'
  log "done in $((SECONDS - start)) s"
  ;;
--ci)
  # the tests the feature changes (the analytics harness tests, the library's unit tests and
  # the element's) rather than the whole suite again: CI runs that on the host
  create_chroot
  start=$SECONDS
  run_inside sh -c 'pkg-config --modversion gstreamer-analytics-1.0 |
      sed "s/^/GStreamer analytics /" &&
    cargo clippy --release --all-targets --features analytics,fault-injection -- -D warnings &&
    cargo test --release --features analytics,fault-injection --lib --test analytics \
      --test element --test element_multi --test safety_net'
  log "done in $((SECONDS - start)) s"
  ;;
*)
  echo "usage: $0 [--create-only | --ci | -- COMMAND ARGS...]" >&2
  exit 2
  ;;
esac
