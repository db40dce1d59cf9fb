# The Debian packages' installer of tools/setup.sh and tools/setup_venv.sh
# (sourced, not run):
#   . tools/install_debs.sh
#   install_missing_debs setup cmake ninja-build ...
# installs those of the packages that are not installed yet (apt-get, with
# sudo when not root), saying so on stderr as "setup: installing ...".
install_missing_debs() {
  local tag=$1 p sudo=""
  shift
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "$tag: installing ${missing[*]}" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
}
