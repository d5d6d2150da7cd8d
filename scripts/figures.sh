#!/usr/bin/env bash
# Regenerates every committed figure with the commands the docs give: the README tour's
# PNGs, the region maps of docs/design.md, the FRFs of docs/posturography.md (with the
# publication figures of a fit and of a group), the noise PSD
# of docs/noise.md, and the reproduction (`dec reproduce`, docs/reproduction/).
#
#   cargo build --release -p dec-cli && scripts/figures.sh    # with target/release/dec
#   scripts/figures.sh path/to/dec                            # with another build
#
# tests/cli_figures.rs runs the same `fig` lines with the test build of `dec` into a
# temporary folder and fails when a committed figure differs from what the current
# renderer draws (SVG text byte for byte, PNG by its decoded pixels), or when a file in
# docs/figures/ or docs/noise/ that is a figure has no line here. So each `fig` line is one
# `dec` command with plain arguments (no quotes or other shell syntax: the test splits it at
# spaces); WORK/ is a temporary folder for intermediate files, a path under docs/ the
# committed figure. The release build takes about 10 s for all of them.
set -euo pipefail
cd "$(dirname "$0")/.."
dec="${1:-target/release/dec}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fig() {
    echo "dec $*" >&2
    "$dec" "${@//WORK\//$work/}" > /dev/null
}

# README.md, "A simulation with its plot", "The sweep" and "A design"
fig simulate --condition 3 --plot docs/figures/condition3.png
fig sweep --frequency 10 --amplitudes logspace:1e-4:1:17 --plot docs/figures/gain.png
fig region --kp -3000:0:1000 --kd -1200:100:1000 --plot docs/figures/region.png
fig region --delay-range 0:0.3:301 --kd -1200:0:241 --plot docs/figures/delay_range.png

# docs/design.md, "Stability region"
fig region --kp -3000:500:200 --kd -100:20:200 --plot docs/figures/region_human.svg
fig region --kp -1000:0:200 --kd -40.5:-37.5:200 --plot docs/figures/region_band_zoom.svg

# docs/posturography.md, "Worked example": the model alone, then a simulated measurement
fig frf --stimulus prts:prts80:0.25 --plot docs/figures/frf-human-prts80.svg
fig simulate --scenario examples/scenarios/prts80-2deg.json --out WORK/run.csv
fig frf --measured WORK/run.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --params params/human.json --plot docs/figures/frf-measured-prts80.svg

# docs/posturography.md, "The publication figure": a fit at two amplitudes, and a group of six at two amplitudes
fig simulate --scenario examples/scenarios/prts80-1deg.json --periodic-start --vestibular-noise 0.0015 --seed 7 --out WORK/a1.csv
fig frf --measured WORK/a1.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/a1.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 7 --out WORK/a4.csv
fig frf --measured WORK/a4.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/a4.json
fig fit --frf WORK/a1.json --frf WORK/a4.json --params params/human.json --free kp,kd,dead_band --plot docs/figures/frf_publication.png
fig fit --frf WORK/a1.json --frf WORK/a4.json --compare dec,ic,ic-reweighting --plot docs/figures/frf_compare.png
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 1 --out WORK/s1.csv
fig frf --measured WORK/s1.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s1.json
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 2 --out WORK/s2.csv
fig frf --measured WORK/s2.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s2.json
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 3 --out WORK/s3.csv
fig frf --measured WORK/s3.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s3.json
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 4 --out WORK/s4.csv
fig frf --measured WORK/s4.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s4.json
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 5 --out WORK/s5.csv
fig frf --measured WORK/s5.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s5.json
fig simulate --scenario examples/scenarios/prts80-2deg.json --periodic-start --vestibular-noise 0.0015 --seed 6 --out WORK/s6.csv
fig frf --measured WORK/s6.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/s6.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 1 --out WORK/t1.csv
fig frf --measured WORK/t1.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t1.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 2 --out WORK/t2.csv
fig frf --measured WORK/t2.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t2.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 3 --out WORK/t3.csv
fig frf --measured WORK/t3.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t3.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 4 --out WORK/t4.csv
fig frf --measured WORK/t4.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t4.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 5 --out WORK/t5.csv
fig frf --measured WORK/t5.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t5.json
fig simulate --scenario examples/scenarios/prts80-4deg.json --periodic-start --vestibular-noise 0.0015 --seed 6 --out WORK/t6.csv
fig frf --measured WORK/t6.csv --columns t,alpha_fs,alpha_bs --stimulus prts:prts80:0.25 --out WORK/t6.json
fig group --frf WORK/s1.json WORK/s2.json WORK/s3.json WORK/s4.json WORK/s5.json WORK/s6.json WORK/t1.json WORK/t2.json WORK/t3.json WORK/t4.json WORK/t5.json WORK/t6.json --plot docs/figures/frf_group.png

# docs/multilink.md, "Charts over one module's gains": the two-link chain over the hip's gains
fig region --params params/two-link.json --joint hip --kp -80:-20:61 --kd -50:-5:46 --plot docs/figures/chain_region_hip.png
# docs/multilink.md, "Simulation": the two-link chain's nonlinear run from a leaning stance
fig simulate --params params/two-link.json --scenario examples/scenarios/two-link-lean.json --plot docs/figures/chain_simulation.png

# docs/multilink.md, "Figures of the chain's FRFs": the two-link preset's FRF by the period map
fig frf --params params/two-link.json --stimulus prts:prts80:0.25 --peak-to-peak 1deg,4deg --plot docs/figures/chain_frf.png

# docs/noise.md, "The 200 × 600 s check at θ = 0" (the figure from 40 of its runs)
fig noise --scenario docs/noise/quiet.json --runs 40 --duration 600 --dead-band 0,0.0028 --plot docs/noise/quiet-psd.svg

# docs/reproduction/ (tests/cli_reproduce.rs compares it byte for byte)
fig reproduce --out docs/reproduction
