#!/usr/bin/env bash
# Lays out the real-data directory that gpsym's tests and docs read (`../shared`, or
# $GPSYM_SHARED), from the public downloads. Nothing is downloaded here: fetch the three sources
# below yourself, unpack them, and point this script at them.
#
#   scripts/layout-data.sh --es6d ES6D_CLONE [--tless TLESS_MODELS] [--ycbv YCBV_MODELS] [--out DIR]
#
#   --es6d   a clone of https://github.com/GANWANSHUI/ES6D (commit a50c303 was used here). It has
#            datasets/tless/3d_models/ (the 30 T-LESS CAD models, ascii PLY in mm, with
#            models_info.json), datasets/tless/tless_gp.json and
#            datasets/ycb/dataset_config/{ycb_gp.json,classes.txt}.
#   --tless  optional: another folder of the 30 T-LESS models with its models_info.json, e.g.
#            `models_cad/` of BOP's tless_models.zip (https://bop.felk.cvut.cz/datasets/).
#            Default: the ES6D clone's datasets/tless/3d_models.
#   --ycbv   the YCB-Video object models as the YCB-Video dataset ships them,
#            `models/<class name>/textured.obj` (metres, centred), e.g. `models/` of
#            YCB_Video_Models.zip. BOP's ycbv_models.zip is another layout (obj_0000NN.ply in
#            mm, NN = line NN of classes.txt) and is not what the tests read.
#   --out    where to lay it out (default ../shared). The result holds data/tless/{models,es6d}
#            and data/ycbv/{models,es6d} as symlinks into the sources; export
#            GPSYM_SHARED=DIR when it is not ../shared.
set -euo pipefail

usage() { sed -n '2,22p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
die() { echo "error: $*" >&2; exit 2; }

es6d="" tless="" ycbv="" out="../shared"
while [ $# -gt 0 ]; do
    case "$1" in
        --es6d) es6d="${2:?}"; shift 2 ;;
        --tless) tless="${2:?}"; shift 2 ;;
        --ycbv) ycbv="${2:?}"; shift 2 ;;
        --out) out="${2:?}"; shift 2 ;;
        -h|--help) usage ;;
        *) die "unknown argument $1 (see --help)" ;;
    esac
done
[ -n "$es6d" ] || die "--es6d ES6D_CLONE is required (see --help)"
abs() { (cd "$1" 2>/dev/null && pwd) || die "$2 $1: not a directory"; }
es6d="$(abs "$es6d" --es6d)" || exit 2
tless="${tless:-$es6d/datasets/tless/3d_models}"
tless="$(abs "$tless" --tless)" || exit 2

need() { [ -e "$1" ] || die "$1 is missing ($2)"; }
need "$tless/models_info.json" "the T-LESS models folder must hold BOP's models_info.json"
n_tless=$(find "$tless" -maxdepth 1 -name 'obj_0000[0-3][0-9].ply' | wc -l)
[ "$n_tless" -eq 30 ] || die "$tless holds $n_tless of the 30 files obj_000001.ply … obj_000030.ply"
need "$es6d/datasets/tless/tless_gp.json" "ES6D's T-LESS grouped primitives"
need "$es6d/datasets/ycb/dataset_config/ycb_gp.json" "ES6D's YCB-V grouped primitives"
need "$es6d/datasets/ycb/dataset_config/classes.txt" "the YCB-V class list"

mkdir -p "$out/data/tless/es6d" "$out/data/ycbv/es6d"
ln -sfn "$tless" "$out/data/tless/models"
ln -sf "$es6d/datasets/tless/tless_gp.json" "$out/data/tless/es6d/tless_gp.json"
ln -sf "$es6d/datasets/ycb/dataset_config/ycb_gp.json" "$out/data/ycbv/es6d/ycb_gp.json"
ln -sf "$es6d/datasets/ycb/dataset_config/classes.txt" "$out/data/ycbv/es6d/classes.txt"

if [ -n "$ycbv" ]; then
    ycbv="$(abs "$ycbv" --ycbv)" || exit 2
    missing=0
    while read -r name; do
        [ -n "$name" ] || continue
        [ -f "$ycbv/$name/textured.obj" ] || { echo "missing: $ycbv/$name/textured.obj" >&2; missing=$((missing + 1)); }
    done < "$es6d/datasets/ycb/dataset_config/classes.txt"
    [ "$missing" -eq 0 ] || die "$missing of the 21 YCB-V meshes are missing under $ycbv (expected <class>/textured.obj)"
    ln -sfn "$ycbv" "$out/data/ycbv/models"
else
    echo "warning: no --ycbv: the YCB-V tests and checks will fail until data/ycbv/models exists" >&2
fi

echo "laid out $out/data (T-LESS: $tless${ycbv:+; YCB-V: $ycbv})"
[ "$out" = "../shared" ] || echo "now: export GPSYM_SHARED=$(abs "$out" --out)"
