# Reference values for natmo's libm self-test (src/interval.rs, LIBM_CASES): prints the table's
# rows. Needs mpmath (pip install mpmath).
# Each argument is an exact binary64 number; mpmath evaluates the function on it exactly
# (mpf(float) is exact) at 60 significant digits and prints 30, from which Rust's correctly
# rounded parser recovers the binary64 nearest to the true value.
from mpmath import mp, mpf, exp, log, power, sin, cos, atan2, nstr
mp.dps = 60
cases = []
def add(f, name, *args):
    a = [mpf(x) for x in args]
    v = f(*a)
    cases.append((name, args, nstr(v, 30, strip_zeros=False, min_fixed=-1, max_fixed=0)))
for x in [1.0, -1.0, 0.5, 0.1, 10.0, -20.5, 2.302585092994046, 88.7, 700.0, -700.0, 1e-10]:
    add(exp, "Exp", x)
for x in [2.0, 0.5, 10.0, 3.0, 1e-300, 1e300, 1.0000001, 0.999, 1e-5, 7.389056098930651]:
    add(log, "Ln", x)
for x, y in [(2.0, 0.5), (10.0, -0.2), (0.3, 1.7), (7.0, 1.0/3.0), (1.0001, 10000.0),
             (123.456, -2.5), (0.5, 60.0), (3.0, 6.0), (2.5, -4.0), (0.9, 0.16666666666666666),
             (1e-3, -0.8333333333333334)]:
    add(power, "Pow", x, y)
# Up to TRIG_ARG_BOUND = 2^40 (beyond it the enclosures do not call sin or cos), with
# numerators of continued-fraction convergents of pi (355, 6167950454, 14885392687, 21053343141),
# whose sines are tiny and need an accurate argument reduction.
trig = [0.5, 1.0, -2.0, 3.0, 100.0, 1e6, 12521366171.764736, 355.0, 1.5707963267948966,
        3.141592653589793, -7.0e9, 6167950454.0, 14885392687.0, 21053343141.0, 2.0**40, -1e12]
for x in trig:
    add(sin, "Sin", x)
for x in trig:
    add(cos, "Cos", x)
for y, x in [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (0.5, -2.0), (-3.0, 0.1), (2.0, 3.0),
             (0.0, -1.0), (1e10, 1e-10), (0.1, 0.7), (-1e-5, -4.0), (7.0, -7.000000001)]:
    add(atan2, "Atan2", y, x)
for name, args, v in cases:
    a = ", ".join(repr(float(x)) for x in args)
    if len(args) == 1:
        a += ", 0.0"
    print(f'    case({name}, {a}, "{v}"),')
