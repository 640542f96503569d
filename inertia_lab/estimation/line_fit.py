"""Online least-squares fits with exact downdate, for the gravitational method.

Alexa et al. 2020, Section 5.1.2, fit the angular velocity of each phase (acceleration,
deceleration) with a straight line by least squares and judge the fit by the correlation
coefficient (Eq. 23), the coefficient of determination (Eq. 24) and a standard error "ES"
(Eq. 25). :class:`RecursiveLineFit` does that fit online; :class:`RecursiveQuadraticFit` fits the
position ``theta(t) = theta0 + omega0 t + 1/2 eps t^2`` instead, which uses the encoder counts
directly rather than their quantised differences.

Both keep centered co-moments (a vector Welford update), so ``add`` and ``remove`` are O(1),
exact (up to rounding) and numerically stable. Times are shifted to an origin at the first
sample added since the fit was last empty, so stamps of 1e2..1e4 s lose no precision. Every
statistic is ``math.nan`` while it is undefined (too few points, zero spread).
"""

from __future__ import annotations

import math

__all__ = ['RecursiveLineFit', 'RecursiveQuadraticFit']

_NAN = math.nan
_sqrt = math.sqrt
_REREFERENCE_AT = frozenset((8, 64, 512, 4096, 32768))


class RecursiveLineFit:
    """Least squares of ``y(t) = intercept + slope * t``, online, with exact ``remove``.

    Units follow the caller: ``t`` in s, ``y`` in its unit (rad/s for the paper's velocity
    fit, so ``slope`` is an angular acceleration in rad/s^2).
    """

    __slots__ = ('n', '_t0', '_mu', '_my', '_suu', '_suy', '_syy', '_sabs')

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Forget every sample."""
        self.n = 0
        self._t0 = 0.0
        self._mu = self._my = 0.0
        self._suu = self._suy = self._syy = 0.0
        self._sabs = 0.0

    def add(self, t: float, y: float) -> None:
        """Add the sample ``(t, y)``."""
        # Hot path (once per sample): locals instead of repeated attribute access; the
        # arithmetic is the same, operation for operation.
        n = self.n
        if n == 0:
            self.clear()
            self._t0 = t
        u = t - self._t0
        n += 1
        self.n = n
        mu = self._mu
        my = self._my
        du = u - mu
        dy = y - my
        f = (n - 1) / n
        self._suu += du * du * f
        self._suy += du * dy * f
        self._syy += dy * dy * f
        self._mu = mu + du / n
        self._my = my + dy / n
        self._sabs += abs(y)

    def remove(self, t: float, y: float) -> None:
        """Remove a sample added before (exact downdate); the caller guarantees it was added."""
        n = self.n
        if n <= 1:
            self.clear()
            return
        u = t - self._t0
        mu = self._mu
        my = self._my
        du = u - mu
        dy = y - my
        f = n / (n - 1)
        self._suu -= du * du * f
        self._suy -= du * dy * f
        self._syy -= dy * dy * f
        self._mu = mu - du / (n - 1)
        self._my = my - dy / (n - 1)
        self._sabs -= abs(y)
        self.n = n - 1

    @property
    def slope(self) -> float:
        """Fitted slope, [y]/s."""
        if self.n < 2 or self._suu <= 0.0:
            return _NAN
        return self._suy / self._suu

    @property
    def intercept(self) -> float:
        """Fitted value at the caller's ``t = 0``, [y]."""
        return self.value_at(0.0)

    def value_at(self, t: float) -> float:
        """Fitted value at time ``t`` (s), [y]."""
        return self._my + self.slope * (t - self._t0 - self._mu)

    @property
    def mean_t(self) -> float:
        """Mean time of the fitted points, s."""
        return self._t0 + self._mu if self.n else _NAN

    @property
    def ss_res(self) -> float:
        """Residual sum of squares, [y]^2 (clamped at 0 against rounding)."""
        if self.n < 2 or self._suu <= 0.0:
            return _NAN
        return max(self._syy - self._suy * self._suy / self._suu, 0.0)

    @property
    def c_cor(self) -> float:
        """Correlation coefficient of t and y, Alexa et al. 2020, Eq. 23, in [-1, 1]."""
        if self.n < 2 or self._suu <= 0.0 or self._syy <= 0.0:
            return _NAN
        return self._suy / math.sqrt(self._suu * self._syy)

    @property
    def r2(self) -> float:
        """Coefficient of determination ``1 - SS_res / SS_tot`` (Alexa et al. 2020, Eq. 24).

        The paper prints Eq. 24 without the squares on the residuals and deviations; this is
        the standard definition (for a line it equals ``c_cor ** 2``).
        """
        if self.n < 3 or self._syy <= 0.0:
            return _NAN
        return 1.0 - self.ss_res / self._syy

    @property
    def residual_se(self) -> float:
        """Residual standard error ``sqrt(SS_res / (n - 2))``, [y]."""
        if self.n < 3:
            return _NAN
        return math.sqrt(self.ss_res / (self.n - 2))

    @property
    def se_pct(self) -> float:
        """Standard error "ES" of Alexa et al. 2020, Section 5.1.2 (Eq. 25), in %.

        The paper's Eq. 25 is garbled (it repeats Eq. 24), so this is defined here as the
        residual standard error relative to the mean ``|y|`` of the fitted points, times 100.
        """
        mean_abs = self._sabs / self.n if self.n else 0.0
        if self.n < 3 or mean_abs <= 0.0:
            return _NAN
        return 100.0 * self.residual_se / mean_abs

    @property
    def slope_se(self) -> float:
        """Standard error of the slope ``residual_se / sqrt(sum (t - mean t)^2)``, [y]/s."""
        if self.n < 3 or self._suu <= 0.0:
            return _NAN
        return self.residual_se / math.sqrt(self._suu)


class RecursiveQuadraticFit:
    """Least squares of ``y(t) = c0 + c1 t + c2 t^2``, online, with exact ``remove``.

    For a position ``theta`` in rad and ``t`` in s: ``acceleration = 2 c2`` (rad/s^2) is the
    ``eps`` of ``theta(t) = theta0 + omega0 t + 1/2 eps t^2``, and :meth:`velocity_at` is the
    fitted angular velocity (rad/s). Internally a regression of y on (u, u^2), u = t - origin,
    with centered co-moments of the vector (u, u^2, y - ref(u)), where ``ref`` is a quadratic
    re-set to the current fit when n reaches 8, 64, 512, ...: the response co-moments then stay
    at residual level, so SS_res (and every standard error) keeps full precision even for the
    R^2 = 1 - 1e-10 of an encoder position.
    """

    __slots__ = ('n', '_t0', '_m1', '_m2', '_my', '_s11', '_s12', '_s22', '_s1y', '_s2y',
                 '_syy', '_sabs', '_r0', '_r1', '_r2')

    def __init__(self) -> None:
        self.clear()

    def clear(self) -> None:
        """Forget every sample."""
        self.n = 0
        self._t0 = 0.0
        self._m1 = self._m2 = self._my = 0.0
        self._s11 = self._s12 = self._s22 = self._s1y = self._s2y = self._syy = 0.0
        self._sabs = 0.0
        self._r0 = self._r1 = self._r2 = 0.0

    # add/remove are the hot path (several calls per sample): a centered Welford step, with
    # locals instead of repeated attribute access -- the same arithmetic, operation for
    # operation (no re-association: results are bit-identical).
    def add(self, t: float, y: float) -> None:
        """Add the sample ``(t, y)``."""
        n = self.n
        if n == 0:
            self.clear()
            self._t0 = t
        n += 1
        self.n = n
        u = t - self._t0
        v = u * u
        self._sabs += abs(y)
        y -= self._r0 + self._r1 * u + self._r2 * v
        f = (n - 1) / n
        k = 1.0 / n
        m1 = self._m1
        m2 = self._m2
        my = self._my
        d1 = u - m1
        d2 = v - m2
        dy = y - my
        self._s11 += d1 * d1 * f
        self._s12 += d1 * d2 * f
        self._s22 += d2 * d2 * f
        self._s1y += d1 * dy * f
        self._s2y += d2 * dy * f
        self._syy += dy * dy * f
        self._m1 = m1 + d1 * k
        self._m2 = m2 + d2 * k
        self._my = my + dy * k
        if n in _REREFERENCE_AT:
            self._rereference()

    def remove(self, t: float, y: float) -> None:
        """Remove a sample added before (exact downdate); the caller guarantees it was added."""
        n = self.n
        if n <= 1:
            self.clear()
            return
        n -= 1
        self.n = n
        u = t - self._t0
        v = u * u
        self._sabs += abs(y) * -1.0
        y -= self._r0 + self._r1 * u + self._r2 * v
        f = -(n + 1) / n
        k = -1.0 / n
        m1 = self._m1
        m2 = self._m2
        my = self._my
        d1 = u - m1
        d2 = v - m2
        dy = y - my
        self._s11 += d1 * d1 * f
        self._s12 += d1 * d2 * f
        self._s22 += d2 * d2 * f
        self._s1y += d1 * dy * f
        self._s2y += d2 * dy * f
        self._syy += dy * dy * f
        self._m1 = m1 + d1 * k
        self._m2 = m2 + d2 * k
        self._my = my + dy * k

    def _rereference(self) -> None:
        """Move the current fit into the reference (exact algebra, done rarely)."""
        d1, d2 = self._coef_w()
        if math.isnan(d1):
            return
        d0 = self._my - d1 * self._m1 - d2 * self._m2
        s1y, s2y = self._s1y, self._s2y
        self._s1y = s1y - d1 * self._s11 - d2 * self._s12
        self._s2y = s2y - d1 * self._s12 - d2 * self._s22
        self._syy = max(self._syy - d1 * s1y - d2 * s2y, 0.0)
        self._my -= d0 + d1 * self._m1 + d2 * self._m2
        self._r0 += d0
        self._r1 += d1
        self._r2 += d2

    def _coef_w(self) -> tuple[float, float]:
        """(b1, b2) of the fit to ``y - ref(u)``; NaN if singular."""
        det = self._s11 * self._s22 - self._s12 * self._s12
        if self.n < 3 or not det > 0.0:
            return _NAN, _NAN
        b1 = (self._s22 * self._s1y - self._s12 * self._s2y) / det
        b2 = (self._s11 * self._s2y - self._s12 * self._s1y) / det
        return b1, b2

    def _coef_u(self) -> tuple[float, float]:
        """(b1, b2) of y = b0 + b1 u + b2 u^2; NaN if singular."""
        b1, b2 = self._coef_w()
        return b1 + self._r1, b2 + self._r2

    @property
    def _mean_y(self) -> float:
        return self._my + self._r0 + self._r1 * self._m1 + self._r2 * self._m2

    @property
    def _ss_tot(self) -> float:
        r1, r2 = self._r1, self._r2
        return (self._syy + 2.0 * (r1 * self._s1y + r2 * self._s2y)
                + r1 * r1 * self._s11 + 2.0 * r1 * r2 * self._s12 + r2 * r2 * self._s22)

    @property
    def acceleration(self) -> float:
        """Second derivative ``2 c2`` of the fit, [y]/s^2 (eps for a position fit)."""
        return 2.0 * self._coef_u()[1]

    def velocity_at(self, t: float) -> float:
        """First derivative of the fit at time ``t`` (s), [y]/s."""
        b1, b2 = self._coef_u()
        return b1 + 2.0 * b2 * (t - self._t0)

    def value_at(self, t: float) -> float:
        """Fitted value at time ``t`` (s), [y]."""
        b1, b2 = self._coef_u()
        u = t - self._t0
        return self._mean_y + b1 * (u - self._m1) + b2 * (u * u - self._m2)

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(c0, c1, c2) in the caller's time (like ``np.polyfit(t, y, 2)[::-1]``)."""
        b1, b2 = self._coef_u()
        t0 = self._t0
        b0 = self._mean_y - b1 * self._m1 - b2 * self._m2
        return b0 - b1 * t0 + b2 * t0 * t0, b1 - 2.0 * b2 * t0, b2

    @property
    def mean_t(self) -> float:
        """Mean time of the fitted points, s."""
        return self._t0 + self._m1 if self.n else _NAN

    @property
    def ss_res(self) -> float:
        """Residual sum of squares, [y]^2 (clamped at 0 against rounding)."""
        b1, b2 = self._coef_w()
        if math.isnan(b1):
            return _NAN
        return max(self._syy - b1 * self._s1y - b2 * self._s2y, 0.0)

    @property
    def r2(self) -> float:
        """Coefficient of determination ``1 - SS_res / SS_tot`` (standard form of Eq. 24)."""
        ss_tot = self._ss_tot
        if self.n < 4 or not ss_tot > 0.0:
            return _NAN
        return 1.0 - self.ss_res / ss_tot

    @property
    def residual_se(self) -> float:
        """Residual standard error ``sqrt(SS_res / (n - 3))``, [y]."""
        if self.n < 4:
            return _NAN
        return math.sqrt(self.ss_res / (self.n - 3))

    @property
    def se_pct(self) -> float:
        """Residual standard error relative to the mean ``|y|`` of the fitted points, in %.

        Same definition as :attr:`RecursiveLineFit.se_pct` (Alexa et al. 2020, Section 5.1.2).
        """
        mean_abs = self._sabs / self.n if self.n else 0.0
        if self.n < 4 or mean_abs <= 0.0:
            return _NAN
        return 100.0 * self.residual_se / mean_abs

    def _inv_diag(self) -> tuple[float, float]:
        det = self._s11 * self._s22 - self._s12 * self._s12
        if self.n < 4 or not det > 0.0:
            return _NAN, _NAN
        return self._s22 / det, self._s11 / det

    @property
    def acceleration_se(self) -> float:
        """Standard error of :attr:`acceleration` (``2 * se(c2)``), [y]/s^2."""
        return 2.0 * self.residual_se * math.sqrt(self._inv_diag()[1])

    def acceleration_se_for(self, sigma: float) -> float:
        """Standard error of :attr:`acceleration` if the residuals were white with standard
        deviation ``sigma`` ([y]) -- e.g. the quantisation floor ``q / sqrt(12)``."""
        return 2.0 * sigma * math.sqrt(self._inv_diag()[1])

    def acceleration_and_se(self, sigma: float) -> tuple[float, float]:
        """``(acceleration, max(acceleration_se, acceleration_se_for(sigma)))`` in one pass
        (the landing detector's test, once per falling sample); the same values, bit for bit,
        as the separate properties."""
        n = self.n
        s11 = self._s11
        s12 = self._s12
        s22 = self._s22
        det = s11 * s22 - s12 * s12
        if n < 3 or not det > 0.0:
            return _NAN, _NAN
        s1y = self._s1y
        s2y = self._s2y
        b1 = (s22 * s1y - s12 * s2y) / det
        b2 = (s11 * s2y - s12 * s1y) / det
        acc = 2.0 * (b2 + self._r2)
        if n < 4:
            return acc, _NAN
        root = _sqrt(s11 / det)
        if b1 != b1:                          # NaN
            rse = _NAN
        else:
            ss = self._syy - b1 * s1y - b2 * s2y
            rse = _sqrt((0.0 if 0.0 > ss else ss) / (n - 3))   # max(ss, 0.0)
        se = 2.0 * rse * root
        floor = 2.0 * sigma * root
        return acc, (floor if floor > se else se)   # max(se, floor), NaN-wise too

    def velocity_se_at(self, t: float) -> float:
        """Standard error of :meth:`velocity_at` at time ``t`` (s), [y]/s."""
        det = self._s11 * self._s22 - self._s12 * self._s12
        if self.n < 4 or not det > 0.0:
            return _NAN
        w = 2.0 * (t - self._t0)
        var = (self._s22 - 2.0 * w * self._s12 + w * w * self._s11) / det
        return self.residual_se * math.sqrt(max(var, 0.0))

    @property
    def slope_se(self) -> float:
        """Standard error of the linear coefficient at the fit origin (first sample), [y]/s."""
        return self.velocity_se_at(self._t0)
