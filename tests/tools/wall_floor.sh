#!/usr/bin/env bash
# The near-wall rounding floor of the integrators against the 40-digit reference (tests/tools/mp_small_loop.py):
# small grains d = 1e-6 ... 1e-3 W off the left wall, dop853-regions at rtol 1e-12 and 1e-13. Not run by CI.
# Run from the repository root after `cargo build --release`.
for cfg in "0.05 1:99" "1.5 30:70" "1.5 90:10"; do set -- $cfg; lam=$1; mix=$2
for f in 1e-6 1e-5 1e-4 1e-3; do y=$(python3 -c "print(repr($f*1.85))")
mp=$(python3 tests/tools/mp_small_loop.py $lam $mix $y 2>/dev/null | tail -1 | awk '{print $2}')
for r in 1e-12 1e-13; do
n=$(./target/release/stripes period --species small --lambda $lam --mix $mix --y0 $y --rtol $r --atol 1e-22 --format csv | tail -1 | cut -d, -f3,4,13)
python3 -c "
from mpmath import mpf
mp='$mp'; n='$n'.split(',')
if not mp or not n[0]: print('$lam $mix $f $r', 'mp',mp,'run',n); raise SystemExit
t=float(n[0]); b=float(n[1]); e=float(mpf(t)-mpf(mp))
print('$lam $mix d=$f W rtol $r', 'rel err %.2e'%(e/t), 'bar %.2e'%(b/t), 'err/bar %.2f'%(abs(e)/b), 'err/(eps W/d) %.2e'%(abs(e)/t/(2.2e-16/$f)), n[2])"
done; done; done
