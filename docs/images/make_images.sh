#!/bin/sh
# Remake the sample pictures of docs/ from a real run (about 4 minutes on 2 busy cores):
#   sh docs/images/make_images.sh
# A small MAP-Elites run, then the assembly guide of one of its robots and the pose check
# of the same robot; a few of the pictures are copied here under fixed names.
set -eu
work=$(mktemp -d)
cat > "$work/small.yaml" <<'YAML'
evaluations: 400
initial_population: 200
batch_size: 100
YAML
modbot evolve --algorithm map-elites --config "$work/small.yaml" --seed 7 --out "$work/run" --quiet
modbot assemble 3,2 --run "$work/run" --out "$work/assembly" > "$work/guide.txt"
modbot pose --robot "$work/assembly/robot.yaml" --sim --out "$work/poses" > /dev/null
here=$(dirname "$0")
cp "$work/assembly/robot.png" "$here/assembly-robot.png"
cp "$work/assembly/step-02.png" "$here/assembly-step-02.png"
cp "$(ls "$work"/assembly/step-*.png | tail -n 1)" "$here/assembly-step.png"
cp "$work/poses/pose-01-"*.png "$here/pose-check.png"
sed "s|$work/run|runs/small|" "$work/guide.txt" > "$here/assembly-guide.txt"
echo "pictures in $here (work files in $work)"
