#!/usr/bin/python3
"""Python's own evaluation of the calc block's random expressions (tests/test_calc.c): each line
of standard input is a Python expression over A, B, C, D (the same tree as the calc expression,
written with Python's operators and the math module, every operation checked for a finite
result by F), tab, and the four input values. Prints the value with 17 significant digits, or
"bad" when Python raises or the result is not finite."""
import math
import sys


def F(x):
    x = float(x)
    if not math.isfinite(x):
        raise ArithmeticError("not finite")
    return x


for line in sys.stdin:
    expr, *values = line.rstrip("\n").split("\t")
    env = dict(zip("ABCD", map(float, values)), math=math, F=F, min=min, max=max, float=float,
               bool=bool)
    try:
        print("%.17g" % F(eval(expr, {"__builtins__": {}}, env)))
    except (ArithmeticError, ValueError):
        print("bad")
