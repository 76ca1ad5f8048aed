"""pcosim_base.matrix_exponential.expm against independent references: the eigen-decomposition
of symmetric matrices (exp of each eigenvalue; accurate to a few ulps of the largest entry),
scipy.linalg.expm over every degree of the approximant and the scaling, a nilpotent chain
(the exact polynomial), and the group property; the pantograph's own discretisation matrices."""
import numpy as np
import pytest
import scipy.linalg

from pcosim_base.matrix_exponential import _THETA, expm

# The norms at which each branch is taken: the four low degrees, then scaling by 2^s.
NORMS = [0.5 * _THETA[3], 0.5 * (_THETA[3] + _THETA[5]), 0.5 * (_THETA[5] + _THETA[7]),
         0.5 * (_THETA[7] + _THETA[9]), 4.0, 40.0, 400.0]


def _with_norm(rng, n, norm, symmetric=False):
    A = rng.standard_normal((n, n))
    if symmetric:
        A = A + A.T
    return A * (norm / np.abs(A).sum(axis=0).max())


@pytest.mark.parametrize("norm", NORMS)
def test_symmetric_matrices_match_their_eigen_decomposition(norm):
    rng = np.random.default_rng(1)
    for n in (1, 2, 5, 10):
        A = _with_norm(rng, n, norm, symmetric=True)
        w, Q = np.linalg.eigh(A)
        ref = (Q * np.exp(w)) @ Q.T
        # both sides carry rounding of order n * eps * ||exp(A)||, amplified by the squarings
        assert np.abs(expm(A) - ref).max() <= 1e-13 * max(1.0, norm) * np.abs(ref).max()


@pytest.mark.parametrize("norm", NORMS)
def test_general_matrices_match_scipy(norm):
    rng = np.random.default_rng(2)
    for n in (2, 6, 10):
        A = _with_norm(rng, n, norm)
        ref = scipy.linalg.expm(A)
        # the same algorithm family: differences are rounding, grown by exp's condition ~ ||A||
        assert np.abs(expm(A) - ref).max() <= 1e-14 * max(1.0, norm) * np.abs(ref).max()


def test_a_nilpotent_chain_gives_the_exact_polynomial():
    N = np.diag(np.full(4, 3.0), k=1)  # N^5 = 0: exp(N) = I + N + N^2/2 + N^3/6 + N^4/24
    exact = np.eye(5) + N + N @ N / 2 + N @ N @ N / 6 + np.linalg.matrix_power(N, 4) / 24
    assert np.allclose(expm(N), exact, rtol=1e-14, atol=1e-14)


def test_the_group_property_and_the_edge_cases():
    A = _with_norm(np.random.default_rng(3), 8, 3.0)
    assert np.allclose(expm(A) @ expm(-A), np.eye(8), atol=1e-13)
    assert expm(np.zeros((3, 3))).tolist() == np.eye(3).tolist()
    assert expm(np.zeros((0, 0))).shape == (0, 0)
    with pytest.raises(ValueError, match="square"):
        expm(np.ones((2, 3)))
    with pytest.raises(ValueError, match="finite"):
        expm(np.array([[np.nan]]))


def test_the_pantographs_discretisation_matches_scipy():
    from pantograph_model import PantographDynamics, SEED_PANTOGRAPH
    dyn = PantographDynamics(SEED_PANTOGRAPH)
    for contact in (True, False):
        for h in (1e-4, 4e-3, 0.05):
            A, B = dyn._A[contact], dyn._B[contact]
            m = A.shape[0]
            big = np.zeros((m + 4, m + 4))
            big[:m, :m], big[:m, m], big[m, m + 1], big[m + 1, m + 2], big[:m, m + 3] = A * h, B[:, 0] * h, 1, 1, B[:, 1] * h
            ref = scipy.linalg.expm(big)
            assert np.abs(expm(big) - ref).max() <= 1e-14 * np.abs(ref).max()


def test_the_balancing_is_an_exact_similarity_that_lowers_the_norm():
    from pcosim_base.matrix_exponential import _balance, _norm1
    A = np.array([[0.0, 1.0, 0.0], [-9e3, -1.0, 4e3], [0.0, 1e-3, -2.0]])
    B, d = _balance(A)
    assert np.all(np.log2(d) == np.round(np.log2(d)))  # powers of 2
    assert np.array_equal(B, A / d[:, None] * d[None, :])  # D^-1 A D, without rounding
    assert _norm1(B) < 0.1 * _norm1(A)
    Ah = 1e-2 * A  # a step of 10 ms (over 1 s, the condition of exp(A) lets the two differ by 3e-14)
    assert np.abs(expm(Ah) - scipy.linalg.expm(Ah)).max() <= 1e-15 * np.abs(scipy.linalg.expm(Ah)).max()
