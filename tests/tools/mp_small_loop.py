#!/usr/bin/env python3
"""An independent reference for small-grain loop periods through the wave: the closed-form path of
appendix A integrated with mpmath at 40 digits, on the same double-precision wave `stripes wave`
prints (so it differs from `--method exact` only by the latter's double-precision quadrature).

    python3 tests/tools/mp_small_loop.py LAMBDA MIX Y0 [DIGITS] [SPLITS] [--large] [--width W]
    e.g. python3 tests/tools/mp_small_loop.py 0.05 1:99 1.85e-06
    (`--large`: a large-grain loop from Y0, through the cell turned half round its axis)

Covers pure starts left of A whose loop passes through the wave (the ordered crossings of
figure 12b). Each piece's time is the integral of dxi / sqrt(s (s + 4 psi(xi))), s = sin(pi xi/W),
along the piece's psi(xi): (A4) on the pure pieces, (A7) and (A19) on the fans, the straight eye
path (A9)/(A12), with the crossings (A5), (A8), (A10), (A20). Each piece is split geometrically
towards both ends (the turning points at the start and at xi_3 are inverse-square-root ends).

Needs `pip install mpmath` and a built binary (STRIPES, default target/release/stripes). Not run
by CI: it is a tool for a person checking a reference that looks wrong (`tests/reference.rs` and
`tests/bars.rs` pin values it gave). On 2026-12-16 it found, for the case above
(T = 31.25502145943552, converged to 1e-20 and moving by at most 1.2e-13 for an ulp of any wave
parameter), `--method exact` 8.8e-11 low with an estimate of 2.3e-11 and every integrator
6.5e-11 high, beyond their bars; both bars have carried those errors since (see the README,
"Fixed: the closed form next to a wall").
"""

import json
import os
import subprocess
import sys

import mpmath as mp

# `--large`: a large-grain loop, traced as the binary traces it, as the small-grain loop from
# `W - y0` of the cell turned half round its axis (`Wave::half_turned`, `reference/large.rs`),
# with the turned wave's doubles formed in double precision exactly as the binary forms them.
large = "--large" in sys.argv
sys.argv = [a for a in sys.argv if a != "--large"]
# `--width W`: the cell's width, passed to `stripes wave` (default the paper's 1.85).
width_args = []
if "--width" in sys.argv:
    i = sys.argv.index("--width")
    width_args = ["--width", sys.argv[i + 1]]
    del sys.argv[i : i + 2]
lam, mix, y0s = sys.argv[1], sys.argv[2], sys.argv[3]
mp.mp.dps = int(sys.argv[4]) if len(sys.argv) > 4 else 40
SPLITS = int(sys.argv[5]) if len(sys.argv) > 5 else 60
binary = os.environ.get("STRIPES", "target/release/stripes")
w = json.loads(
    subprocess.run(
        [binary, "wave", "--lambda", lam, "--mix", mix] + width_args, capture_output=True, text=True, check=True
    ).stdout
)
# Exactly the doubles the binary uses.
if large:
    width = float(w["width"])
    w = dict(
        w,
        xi_a=width - float(w["xi_c"]),
        psi_a=float(w["psi_c"]),
        xi_c=width - float(w["xi_a"]),
        psi_c=float(w["psi_a"]),
        phi_eye=1.0 - float(w["phi_eye"]),
    )
    y0s = repr(width - float(y0s))
W = mp.mpf(float(w["width"]))
l = mp.mpf(float(lam))
e = mp.mpf(float(w["phi_eye"]))
xa, pa, xc, pc = (mp.mpf(float(w[k])) for k in ("xi_a", "psi_a", "xi_c", "psi_c"))
y0 = mp.mpf(float(y0s))


def s(y):
    return mp.sin(mp.pi * y / W)


psi0 = -s(y0) / 4  # (A4)
xi1 = xa + (psi0 - pa) / l  # (A5)
xi2 = xa + (psi0 - pa) / (e * e * l)  # (A8)
psi2 = pa + (2 * e - 1) * (psi0 - pa) / (e * e)
slope = -l * (1 - e)


def eye(x):  # (A9)/(A12)
    return psi2 + slope * (x - xi2)


xi3 = mp.findroot(lambda x: -s(x) / 4 - eye(x), (xi2 + (xc - xi2) / 100, xc), solver="anderson")  # (A10)
xi5 = xc - (mp.sqrt(-psi0) + mp.sqrt(-pc)) ** 2 / l  # (A20)
# The lower fan meets the eye's lower chord (6.33) where (A19) equals it. The chord is drawn
# from A; on the wave's doubles it misses C by dc (~1e-16), so the lower fan's path meets it
# not at xi2 but at xi2l, the root of 2e u^2 - 2 sqrt(-psi0) u + dc = 0 in u = sqrt(l (xc - x))
# next to sqrt(-psi0)/e. Next to C the path is nearly vertical, and the 4e-16 between the two
# was 1.1e-8 of time there (large grains 1e-8 W off the wall, W = 3, Lambda = 20, 1:99): the
# lower fan taken from xi2 ran through the eye's tip a second time.
dc = pc - (pa + (2 * e - 1) * l * (xc - xa))
xi2l = xc - ((mp.sqrt(-psi0) + mp.sqrt(-psi0 - 2 * e * dc)) / (2 * e)) ** 2 / l


def upper_fan(x):  # (A7)
    return pa - l * (x - xa) + 2 * mp.sqrt(psi0 - pa) * mp.sqrt(l * (x - xa))


def lower_fan(x):  # (A19)
    return pc + l * (xc - x) - 2 * mp.sqrt(-psi0) * mp.sqrt(l * (xc - x))


def piece(psi, a, b):
    f = lambda x: 1 / mp.sqrt(s(x) * (s(x) + 4 * psi(x)))
    span = b - a
    pts = {a, b}
    for k in range(1, SPLITS + 1):
        pts.add(a + span * mp.mpf(2) ** -k)
        pts.add(b - span * mp.mpf(2) ** -k)
    return mp.re(mp.quad(f, sorted(pts)))


assert y0 < xa <= xi1 <= xi2 <= xi3 <= xc and xa <= xi5 <= xi2l, "not a loop through the wave"
parts = [
    ("pure-small-upper", piece(lambda x: psi0, y0, xi1)),
    ("upper-fan", piece(upper_fan, xi1, xi2)),
    ("eye (both halves)", 2 * piece(eye, xi2, xi3)),
    ("lower-fan", piece(lower_fan, xi5, xi2l)),
    ("pure-small-lower", piece(lambda x: psi0, y0, xi5)),
]
for name, t in parts:
    print(f"{name:18} {mp.nstr(t, 20)}")
print(f"{'period':18} {mp.nstr(sum(t for _, t in parts), 20)}")
# Where between xi2 and xi2l the path leaves the eye the wave's doubles leave open: the same
# loop with the lower fan from xi2, the other end of what the reference can say.
glued = sum(t for name, t in parts if name != "lower-fan") + piece(lower_fan, xi5, xi2)
print(f"{'period from xi2':18} {mp.nstr(glued, 20)}")
