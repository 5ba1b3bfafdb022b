#!/bin/sh
# Fills fuzz/corpus/<target>/ with seed inputs: small C3D and TRC files of the shared corpus
# (../../shared/data relative to this folder, or $LINKFIT_DATA) and the repository's model and
# map files. The corpus folder is not committed.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
data=${LINKFIT_DATA:-$here/../../shared/data}
mkdir -p "$here/corpus/c3d" "$here/corpus/trc" "$here/corpus/model_toml" "$here/corpus/label_map" "$here/corpus/fit"
if [ -d "$data" ]; then
    find "$data" -iname '*.c3d' -size -300k -type f | sort | while read -r f; do
        cp "$f" "$here/corpus/c3d/$(echo "$f" | cksum | cut -d' ' -f1).c3d"
    done
    find "$data" -iname '*.trc' -size -200k -type f | sort | while read -r f; do
        cp "$f" "$here/corpus/trc/$(echo "$f" | cksum | cut -d' ' -f1).trc"
    done
else
    echo "no corpus at $data: C3D and TRC targets start from an empty corpus" >&2
fi
cp "$here"/../crates/data/src/model/builtin/*.toml "$here"/../examples/models/*.toml "$here/corpus/model_toml/"
cp "$here"/../examples/maps/*.toml "$here/corpus/label_map/"
echo "seeded: $(ls "$here/corpus/c3d" | wc -l) C3D, $(ls "$here/corpus/trc" | wc -l) TRC, \
$(ls "$here/corpus/model_toml" | wc -l) models, $(ls "$here/corpus/label_map" | wc -l) maps"
