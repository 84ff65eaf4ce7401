r"""The product-rule sums of the rotation's dual Taylor recursion, in vector instructions.

One quadratic term ``x[ia] x[ib]`` of the dual state (K = 9 columns: the nominal solution and
its 8 directional derivatives) at Taylor order k needs, over ``i = 0..k`` with ``a = C[i, ia]``
and ``b = C[k - i, ib]``,

    s_0 = sum_i a_0 b_0,     s_j = sum_i (a_0 b_j + a_j b_0)   (j = 1..8),

each summed in the order of i (:func:`._kernels.rotation.taylor_rotation`). Compiled as scalar
code this is 25 floating-point instructions per i, most of the rotation's Newton iteration. The
eight derivative columns are independent lanes of the same operations, so here they run as one
8-wide vector with, lane by lane, the operations the scalar kernel compiled to
(``fastmath={"contract"}``): ``s_j + fma(a_0, b_j, a_j b_0)`` and ``fma(a_0, b_0, s_0)``. The
sums are therefore the scalar kernel's to the last bit (``tests/planning/test_dual_sums.py``
checks that against the scalar loop compiled as before).

:func:`dual_sums` is the plain-Python form (the interpreted twins of
:mod:`tosscatch._interpreted` run it; without fused multiply-adds it agrees to rounding); inside
compiled code it is the vector form (a numba ``overload`` built on an ``intrinsic``: LLVM's
``llvm.fma`` on ``<8 x double>``, written out because neither the loop vectorizer nor the
SLP vectorizer packs the eight accumulators).
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir  # type: ignore[import-untyped]
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload

from tosscatch._validate import Array

__all__ = ["dual_sums"]


def dual_sums(C: Array, k: int, ia: int, ib: int) -> tuple[float, ...]:
    """``(s_0, ..., s_8)`` of the term ``x[ia] x[ib]`` at order k of the Taylor coefficients C
    (p + 1, N, 9) (module docstring)."""
    s = [0.0] * 9
    for i in range(k + 1):
        a = C[i, ia]
        b = C[k - i, ib]
        a0 = a[0]
        b0 = b[0]
        s[0] += a0 * b0
        for j in range(1, 9):
            s[j] += a0 * b[j] + a[j] * b0
    return tuple(s)


@intrinsic
def _vector_sums(typingctx: Any, C: Any, k: Any, ia: Any, ib: Any) -> Any:
    """:func:`dual_sums` as LLVM IR: a loop over i with a scalar and an 8-wide accumulator."""
    ret = types.UniTuple(types.float64, 9)
    sig = ret(C, k, ia, ib)

    def codegen(context: Any, builder: Any, sig: Any, args: Any) -> Any:
        ary = context.make_array(sig.args[0])(context, builder, args[0])
        k, ia, ib = args[1], args[2], args[3]
        f64, i32, i64 = ir.DoubleType(), ir.IntType(32), ir.IntType(64)
        v8 = ir.VectorType(f64, 8)
        n = builder.extract_value(ary.shape, 1)
        K = builder.extract_value(ary.shape, 2)  # 9, C-contiguous (the callers' contract)
        fma8 = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(v8, [v8, v8, v8]), "llvm.fma.v8f64"
        )
        fma1 = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(f64, [f64, f64, f64]), "llvm.fma.f64"
        )
        # accumulators in entry-block allocas: LLVM promotes them to registers
        s0_ptr = cgutils.alloca_once_value(builder, ir.Constant(f64, 0.0))
        sv_ptr = cgutils.alloca_once_value(builder, ir.Constant(v8, [0.0] * 8))
        undef = ir.Constant(v8, ir.Undefined)
        lane0 = ir.Constant(ir.VectorType(i32, 8), [0] * 8)
        one = ir.Constant(i64, 1)

        def splat(x: Any) -> Any:
            v = builder.insert_element(undef, x, ir.Constant(i32, 0))
            return builder.shuffle_vector(v, undef, lane0)

        with cgutils.for_range(builder, builder.add(k, one)) as loop:
            i = loop.index
            row_a = builder.mul(builder.add(builder.mul(i, n), ia), K)  # C[i, ia, 0]
            row_b = builder.mul(builder.add(builder.mul(builder.sub(k, i), n), ib), K)
            pa = builder.gep(ary.data, [row_a])
            pb = builder.gep(ary.data, [row_b])
            a0 = builder.load(pa)
            b0 = builder.load(pb)
            av = builder.load(builder.bitcast(builder.gep(pa, [one]), v8.as_pointer()), align=8)
            bv = builder.load(builder.bitcast(builder.gep(pb, [one]), v8.as_pointer()), align=8)
            lanes = builder.call(fma8, [splat(a0), bv, builder.fmul(av, splat(b0))])
            builder.store(builder.fadd(builder.load(sv_ptr), lanes), sv_ptr)
            builder.store(builder.call(fma1, [a0, b0, builder.load(s0_ptr)]), s0_ptr)
        sv = builder.load(sv_ptr)
        values = [builder.load(s0_ptr)]
        values += [builder.extract_element(sv, ir.Constant(i32, j)) for j in range(8)]
        return context.make_tuple(builder, ret, values)

    return sig, codegen


@overload(dual_sums)
def _dual_sums_compiled(C: Any, k: Any, ia: Any, ib: Any) -> Any:
    def impl(C: Any, k: Any, ia: Any, ib: Any) -> Any:
        # (numba supplies the typing context, the first parameter of the intrinsic)
        return _vector_sums(C, k, ia, ib)  # type: ignore[call-arg]

    return impl
