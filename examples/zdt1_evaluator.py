#!/usr/bin/env python3
"""ZDT1 (Zitzler, Deb & Thiele 2000) as an outside evaluator of `liftopt optimize`: the smallest complete example
of a user's own model behind [search.evaluator].

liftopt writes the design request to the file named by $LIFTOPT_REQUEST (request.json in a work folder of its
own) and runs this script there; the script writes the result document to $LIFTOPT_RESULT (result.json beside
the request). Standard library only.

    f1 = x1,  g = 1 + 9 (x2 + ... + x6) / 5,  f2 = g (1 - sqrt(f1 / g)),  x in [0, 1]^6

the same function as liftopt's built-in `optimize --problem zdt1` (optimizer/test_problems.cpp).
"""
import json
import math
import os
import sys


def zdt1(x):
    g = 1.0 + 9.0 * sum(x[1:]) / (len(x) - 1)
    f1 = x[0]
    return f1, g * (1.0 - math.sqrt(f1 / g))


def main():
    request_path = os.environ["LIFTOPT_REQUEST"]
    result_path = os.environ.get("LIFTOPT_RESULT", os.path.join(os.path.dirname(request_path), "result.json"))
    with open(request_path) as f:
        request = json.load(f)
    design = request["design"]
    x = [float(design[f"x{i}"]) for i in range(1, 7)]
    if not all(0.0 <= v <= 1.0 for v in x):
        result = {"error": f"a design outside [0, 1]^6: {x}"}
    else:
        f1, f2 = zdt1(x)
        # exact values: a standard error of 0 (a noisy model would give its own, or leave it out: unknown)
        result = {"objectives": {"f1": {"mean": f1, "stderr": 0.0}, "f2": {"mean": f2, "stderr": 0.0}},
                  "extra": {"g": 1.0 + 9.0 * sum(x[1:]) / 5}}
    # written whole and then renamed, so liftopt never reads half a file
    tmp = result_path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(result, f)
    os.replace(tmp, result_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
