r"""Compiled hot loops of the catch planner (numba, ``cache=True``), by concept.

- :mod:`.rotation`: the Taylor recursion, shooting map, Newton iteration and warm-start
  shift of the rotational BVP;
- :mod:`.dual_sums`: the product-rule sums of the recursion's dual state as 8-wide vector
  instructions (an LLVM intrinsic, the scalar code's operations lane by lane);
- :mod:`.translation`: the closed-form cost, slope and window of the free final time;
- :mod:`.checks`: the residual checks of a plan, written independently of the two above.

The planner's inner loops are many small floating-point operations on a few dozen numbers
(a Taylor recursion of order 20 on 20 states, a cost evaluation on 3 axes): in NumPy each
operation costs microseconds of call overhead, which is what these kernels remove. They are
plain loops over the same maths as the modules that call them; each has an independent NumPy
implementation in ``tests/planning/test_planning_kernels.py`` that it is checked against on
random inputs to rounding.

Compilation happens on the first call of each kernel in a fresh environment (about 16 s of
CPU time for all of them on the 2-core development machine, three quarters of a first
``tosscatch pizza``'s compilation; the planner's larger calls, the rotation's whole Newton
iteration above all, cost compilation time that their run time saves on every plan;
``benchmarks/bench_plan.py`` measures it; a call passes ``bool`` arguments as variables, not
literals, so that each kernel compiles one signature) and is cached
on disk next to the kernel's file (``__pycache__``, or numba's user-wide cache where that is not
writable), so later processes only load it (a fraction of a second). ``tosscatch warmup``
compiles them ahead, and ``tosscatch pizza`` compiles them in a child process during the toss
when the cache lacks them (:mod:`tosscatch._warmup`, which lists each kernel's signature).
Writing style that keeps compilation short: element loops rather than slice assignments or
array expressions, no formatted exception messages.
"""
