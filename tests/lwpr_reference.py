"""A plain, slow LWPR written straight from the algorithm, to check the numba kernels against.

One Python object per receptive field, a Python loop over RFs and samples, NumPy for the small
vector algebra, no early exits and no tricks. It follows the algorithm as documented in
``docs/lwpr.md``; the fast implementation in ``interrobot.learners`` must agree with it to
round-off on short streams.
"""

from __future__ import annotations

import numpy as np

W_ACTIVE = 0.001


def derivative_ok(n_data, lam0):
    """Projections with enough data for the full gradient's H and R terms: n_r (1 - λ₀) > 0.1."""
    return n_data * (1.0 - lam0) > 0.1


def dJ1_dw_full(e_cv, e, s, SS, H, R, E, W, ok):
    """∂J1/∂w of the current sample, J1 = E / W the leave-one-out cost (VDS 2005, appendix).

    e_cv: the sample's leave-one-out residual; e: its residual after the update; s (R,): its
    projections under the updated model; SS (R,): the updated sums of squares; H, R (R,): the
    memory traces Σ w s_r e_cv / (1 - h) and Σ w² s_r² e_cv² / (1 - h) of the *earlier* samples;
    E, W: the updated Σ w e_cv² and Σ w; ok (R,): projections whose terms are used.
    """
    Ps = np.where(ok, s / SS, 0.0)
    return (e_cv**2 - E / W - np.sum(2.0 * Ps * e * H + 2.0 * Ps**2 * R)) / W


def dq_dM(M, dx):
    """∂q/∂M_am = 2 (M dx)_a dx_m for q = |M dx|² (every element; only the free ones are used)."""
    return 2.0 * np.outer(M @ dx, dx)


def activation(q: float, kernel: str) -> float:
    if kernel == "gaussian":
        return float(np.exp(-0.5 * q))
    return float(max(1.0 - 0.25 * q, 0.0) ** 2)


class RefRF:
    """One local linear model: centre, metric D = MᵀM, and its incremental PLS statistics."""

    def __init__(self, x, y, M, alpha, p):
        n = x.size
        self.c = x.copy()
        self.M = M.copy()
        self.D = M.T @ M
        self.alpha = alpha.copy()
        self.log_alpha = np.clip(np.log(alpha), -30.0, 30.0)
        self.h_meta = np.zeros((n, n))
        self.nreg = 2 if n >= 2 else 1
        self.trust = False
        self.mean_x = x.copy()
        self.var_x = np.zeros(n)
        self.beta0 = float(y)
        self.beta = np.zeros(n)
        self.U = np.eye(n)
        self.P = np.eye(n)
        self.SXY = np.zeros((n, n))
        self.SSX = np.zeros((n, n))
        self.SS = np.full(n, p["init_S2"])
        self.SY = np.zeros(n)
        # The creating sample counts as seen, with activation 1 and zero residual input.
        self.sum_w = np.ones(n)
        self.n_data = np.ones(n)
        self.sum_e_cv2 = np.zeros(n)
        self.sum_e2 = 0.0
        self.lam = np.full(n, p["init_lambda"])
        # Memory traces of the full metric gradient (dist_gradient="full").
        self.H = np.zeros(n)
        self.Rt = np.zeros(n)
        # regression="rls": every sample seen with its discounted weight, and the prior's
        # discount; the local model is solved afresh from them (batch weighted ridge regression).
        self.rls = p.get("regression", "pls") == "rls"
        if self.rls:
            self.nreg = 1
            self.seen = [(x.copy(), float(y), 1.0)]
            self.prior = p["init_S2"]
            self.inv_cov = np.eye(n) / p["init_S2"]

    def solve(self):
        """rls: weighted means, inverse covariance (with the ridge prior) and coefficients of the
        samples seen, in batch form."""
        X = np.array([s[0] for s in self.seen])
        Y = np.array([s[1] for s in self.seen])
        om = np.array([s[2] for s in self.seen])
        mean_x = om @ X / om.sum()
        Z = X - mean_x
        C = self.prior * np.eye(X.shape[1]) + (Z * om[:, None]).T @ Z
        inv_cov = np.linalg.inv(C)
        beta = inv_cov @ (Z.T @ (om * (Y - om @ Y / om.sum())))
        return inv_cov, beta

    def projections(self, z):
        """s_r and the residual input xres_r entering each projection r."""
        s = np.zeros(self.nreg)
        xres = np.zeros((self.nreg, z.size))
        cur = z.copy()
        for r in range(self.nreg):
            xres[r] = cur
            s[r] = self.U[r] @ cur
            cur = cur - s[r] * self.P[r]
        return s, xres

    def predict(self, x):
        """The local prediction at x and its leverage factor (Σ s_r² / SS_r; rls: zᵀC⁻¹z)."""
        if self.rls:
            z = x - self.mean_x
            return self.beta0 + self.beta @ z, float(z @ self.inv_cov @ z)
        s, _ = self.projections(x - self.mean_x)
        return self.beta0 + self.beta[: self.nreg] @ s, float(np.sum(s**2 / self.SS[: self.nreg]))

    def update(self, x, y, w, dx, q, p):
        n = x.size
        R = self.nreg
        # Weighted means with forgetting.
        w_old = self.lam[0] * self.sum_w[0]
        w_new = w_old + w
        self.mean_x = (w_old * self.mean_x + w * x) / w_new
        self.var_x = (w_old * self.var_x + w * (x - self.mean_x) ** 2) / w_new
        self.beta0 = (w_old * self.beta0 + w * y) / w_new
        z = x - self.mean_x
        yres = y - self.beta0
        if self.rls:
            self._update_rls(x, y, w, dx, q, z, yres, p)
            return
        # Leave-one-out residuals and PLS targets, from the model before the update.
        s, xres = self.projections(z)
        partial = np.cumsum(self.beta[:R] * s)
        e_cv = yres - partial
        target = np.concatenate(([yres], e_cv[:-1]))
        full = p["dist_gradient"] == "full"
        for r in range(R):
            lr = self.lam[r]
            self.SXY[r] = lr * self.SXY[r] + w * target[r] * xres[r]
            norm = np.linalg.norm(self.SXY[r])
            if norm > 0:
                self.U[r] = self.SXY[r] / norm
            self.SS[r] = lr * self.SS[r] + w * s[r] ** 2
            self.SY[r] = lr * self.SY[r] + w * s[r] * target[r]
            self.SSX[r] = lr * self.SSX[r] + w * s[r] * xres[r]
            self.beta[r] = self.SY[r] / self.SS[r]
            self.P[r] = self.SSX[r] / self.SS[r]
            self.sum_w[r] = lr * self.sum_w[r] + w
            self.n_data[r] = lr * self.n_data[r] + 1
            if not full:
                self.sum_e_cv2[r] = lr * self.sum_e_cv2[r] + w * e_cv[r] ** 2
        if not full:
            e = target[R - 1] - self.beta[R - 1] * s[R - 1]  # training residual after the update
            self.sum_e2 = self.lam[R - 1] * self.sum_e2 + w * e**2
        else:
            # The reference library's error statistics: the residual under the updated model, and
            # both sums only once the RF has seen enough data (its first residuals are junk).
            s_new, _ = self.projections(z)
            e_new = yres - self.beta[:R] @ s_new
            if derivative_ok(self.n_data[0], self.lam[0]):
                self.sum_e_cv2[:R] = self.lam[:R] * self.sum_e_cv2[:R] + w * e_cv**2
                self.sum_e2 = self.lam[R - 1] * self.sum_e2 + w * e_new**2
        if self.n_data[0] > 2 * n:
            self.trust = True

        if p["update_D"] and p["dist_gradient"] == "leading":
            h = w * np.sum(s**2 / self.SS[:R])
            if h < 1.0:
                E = self.sum_e_cv2[R - 1]
                W = self.sum_w[R - 1]
                self._metric_step(w, dx, q, (e_cv[R - 1] ** 2 - E / W) / W, p)
        elif p["update_D"]:
            # Full gradient, with the sample's projections and residual under the updated model.
            ok = derivative_ok(self.n_data[:R], self.lam[0])
            if ok[0]:
                h = w * np.sum(np.where(ok, s_new**2 / self.SS[:R], 0.0))
                if h < 1.0:
                    E = self.sum_e_cv2[R - 1]
                    W = self.sum_w[R - 1]
                    ecv = e_cv[R - 1]
                    dJ1dw = dJ1_dw_full(
                        ecv, e_new, s_new, self.SS[:R], self.H[:R], self.Rt[:R], E, W, ok
                    )
                    tm = self._metric_step(w, dx, q, dJ1dw, p)
                    # The traces take this sample after its own gradient (they hold the earlier
                    # samples), with the transient multiplier, forgetting with λ_r.
                    lam = self.lam[:R]
                    H = lam * self.H[:R] + (w / (1.0 - h)) * s_new * ecv * tm
                    Rt = lam * self.Rt[:R] + (w**2 * ecv**2 / (1.0 - h)) * s_new**2 * tm
                    self.H[:R] = np.where(ok, H, self.H[:R])
                    self.Rt[:R] = np.where(ok, Rt, self.Rt[:R])

        self.lam[:R] = p["tau_lambda"] * self.lam[:R] + p["final_lambda"] * (1 - p["tau_lambda"])

        if p.get("add_rule", "count") == "count":
            ready, floor = self.n_data[R - 1] > 2 * n, 0.0
        else:  # the reference library's test
            n_last = self.n_data[R - 1]
            ready = n_last * (1 - self.lam[R - 1]) > 0.5 and n_last > 0.99 * self.n_data[0]
            floor = 1e-10
        if R < n and ready:
            mse = self.sum_e_cv2[:R] / self.sum_w[:R] + floor
            if mse[R - 1] < p["add_threshold"] * mse[R - 2]:
                self.nreg += 1

    def _update_rls(self, x, y, w, dx, q, z, yres, p):
        lam = self.lam[0]
        e_cv = yres - self.beta @ z  # the coefficients before this sample
        self.seen = [(xs, ys, lam * om) for xs, ys, om in self.seen] + [(x.copy(), float(y), w)]
        self.prior *= lam
        self.inv_cov, self.beta = self.solve()
        e = yres - self.beta @ z
        self.sum_w[0] = lam * self.sum_w[0] + w
        self.n_data[0] = lam * self.n_data[0] + 1
        self.sum_e_cv2[0] = lam * self.sum_e_cv2[0] + w * e_cv**2
        self.sum_e2 = lam * self.sum_e2 + w * e**2
        if self.n_data[0] > 2 * x.size:
            self.trust = True
        if p["update_D"]:
            h = w * float(z @ self.inv_cov @ z)
            if h < 1.0:
                E, W = self.sum_e_cv2[0], self.sum_w[0]
                self._metric_step(w, dx, q, (e_cv**2 - E / W) / W, p)
        self.lam[:1] = p["tau_lambda"] * self.lam[:1] + p["final_lambda"] * (1 - p["tau_lambda"])

    def _metric_step(self, w, dx, q, dJ1dw, p):
        """One step on M down ∂J/∂M = ∂J1/∂w ∂w/∂M + penalty; returns the transient multiplier."""
        n = dx.size
        R = self.nreg
        E = self.sum_e_cv2[R - 1]
        W = self.sum_w[R - 1]
        tm = min((self.sum_e2 / (E + 1e-10)) ** 4, 1.0)
        d2J1dw2 = -2.0 * dJ1dw / W
        if p["kernel"] == "gaussian":
            dwdq, ddwdqdq = -0.5 * w, 0.25 * w
        else:
            dwdq, ddwdqdq = -0.5 * (1.0 - 0.25 * q), 0.125
        penalty = p["penalty"] / n
        M, D = self.M, self.D
        # Gradients over all elements; only the free ones (upper triangle / diagonal) are used.
        dq = dq_dM(M, dx)
        dwdM = dwdq * dq
        grad = dJ1dw * dwdM + (w / W) * 4.0 * penalty * (M @ D)
        ddq = 2.0 * np.outer(np.ones(n), dx**2)
        ddw = ddwdqdq * dq**2 + dwdq * ddq
        row2 = np.sum(M**2, axis=1)
        max_step = 0.1 * np.max(np.abs(M))
        free = np.eye(n, dtype=bool) if p["diag_only"] else np.triu(np.ones((n, n), dtype=bool))
        for a in range(n):
            for m in range(n):
                if not free[a, m]:
                    continue
                g = grad[a, m]
                if p["meta"]:
                    la = self.log_alpha[a, m] - p["meta_rate"] * g * self.h_meta[a, m]
                    self.log_alpha[a, m] = np.clip(la, -30.0, 30.0)
                    self.alpha[a, m] = np.exp(self.log_alpha[a, m])
                step = -self.alpha[a, m] * tm * g
                if abs(step) > max_step:
                    self.alpha[a, m] *= 0.5
                    if p["meta"]:
                        self.log_alpha[a, m] = np.clip(np.log(self.alpha[a, m]), -30.0, 30.0)
                    step = 0.0
                else:
                    M[a, m] += step
                if p["meta"]:
                    dd_pen = 4.0 * penalty * (D[m, m] + row2[a] + M[a, m] ** 2)
                    curv = dJ1dw * ddw[a, m] + d2J1dw2 * dwdM[a, m] ** 2 + (w / W) * dd_pen
                    f = min(max(1.0 - self.alpha[a, m] * tm * curv, 0.0), 1.0)
                    self.h_meta[a, m] = self.h_meta[a, m] * f + step
        self.D = M.T @ M
        if p["diag_only"]:
            self.D = np.diag(np.diag(self.D))
        return tm


class RefLWPR:
    """Reference model: ``update(x, y)`` one sample at a time, ``predict(x)`` one sample."""

    def __init__(self, n_in, n_out, init_D, init_alpha, norm_in=None, norm_out=None, **params):
        p = dict(
            w_gen=0.1,
            w_prune=1.0,
            diag_only=True,
            update_D=True,
            meta=False,
            meta_rate=250.0,
            penalty=1e-6,
            init_lambda=0.999,
            final_lambda=0.99999,
            tau_lambda=0.9999,
            init_S2=1e-10,
            add_threshold=0.5,
            kernel="gaussian",
            dist_gradient="full",
        )
        p.update(params)
        self.p = p
        self.n_in, self.n_out = n_in, n_out
        self.init_D = np.asarray(init_D, dtype=float)
        self.init_M = np.linalg.cholesky(self.init_D).T  # upper triangular, D = MᵀM
        self.init_alpha = np.asarray(init_alpha, dtype=float)
        self.norm_in = np.ones(n_in) if norm_in is None else np.asarray(norm_in, dtype=float)
        self.norm_out = np.ones(n_out) if norm_out is None else np.asarray(norm_out, dtype=float)
        self.rfs: list[list[RefRF]] = [[] for _ in range(n_out)]
        self.n_pruned = [0] * n_out

    def update(self, x, y):
        p = self.p
        xn = np.asarray(x, dtype=float) / self.norm_in
        yn = np.atleast_1d(np.asarray(y, dtype=float)) / self.norm_out
        for o in range(self.n_out):
            rfs = self.rfs[o]
            ws = []
            for rf in rfs:
                dx = xn - rf.c
                q = float(dx @ rf.D @ dx)
                w = activation(q, p["kernel"])
                ws.append(w)
                if w > W_ACTIVE:
                    rf.update(xn, yn[o], w, dx, q, p)
            order = sorted(range(len(ws)), key=lambda k: (-ws[k], k))
            w_max = ws[order[0]] if ws else 0.0
            w_sec = ws[order[1]] if len(ws) > 1 else 0.0
            if w_max <= p["w_gen"]:
                best = rfs[order[0]] if ws else None
                if best is not None and w_max > 0.1 * p["w_gen"] and best.trust:
                    rfs.append(RefRF(xn, yn[o], best.M, best.alpha, p))
                else:
                    rfs.append(RefRF(xn, yn[o], self.init_M, self.init_alpha, p))
            elif len(ws) > 1 and w_sec > p["w_prune"]:
                k1, k2 = order[0], order[1]
                t1, t2 = np.trace(rfs[k1].D), np.trace(rfs[k2].D)
                victim = k1 if t1 > t2 else k2 if t2 > t1 else max(k1, k2)
                # Same bookkeeping as the fast version: the last RF moves into the freed slot.
                last = rfs.pop()
                if victim < len(rfs):
                    rfs[victim] = last
                self.n_pruned[o] += 1

    def discount(self, f):
        """Every forgetting sum times f (one forgetting step with λ = f, without a sample)."""
        for rfs in self.rfs:
            for rf in rfs:
                for name in ("SXY", "SSX", "SS", "SY", "sum_w", "n_data", "sum_e_cv2", "H", "Rt"):
                    setattr(rf, name, getattr(rf, name) * f)
                rf.sum_e2 *= f
                if rf.rls:
                    rf.seen = [(xs, ys, f * om) for xs, ys, om in rf.seen]
                    rf.prior *= f
                    rf.inv_cov, rf.beta = rf.solve()

    def predict(self, x, cutoff=0.001):
        """(y, conf): the weighted mean of the trustworthy local predictions, and the standard
        deviation of the mixture of local predictive distributions."""
        xn = np.asarray(x, dtype=float) / self.norm_in
        y = np.zeros(self.n_out)
        conf = np.full(self.n_out, 1e20)
        for o in range(self.n_out):
            ws, ys, vs = [], [], []
            for rf in self.rfs[o]:
                if not rf.trust:
                    continue
                dx = xn - rf.c
                w = activation(float(dx @ rf.D @ dx), self.p["kernel"])
                if w > cutoff:
                    yk, lev = rf.predict(xn)
                    R = rf.nreg
                    mse = rf.sum_e_cv2[R - 1] / rf.sum_w[R - 1]
                    ws.append(w)
                    ys.append(yk)
                    vs.append(mse * (1.0 + w * lev))
            if ws:
                ws, ys, vs = np.array(ws), np.array(ys), np.array(vs)
                mean = ws @ ys / ws.sum()
                a = ys[0]  # moments about the first local prediction (as the kernel)
                var = ws @ (vs + (ys - a) ** 2) / ws.sum() - (mean - a) ** 2
                y[o] = mean * self.norm_out[o]
                conf[o] = np.sqrt(max(var, 0.0)) * self.norm_out[o]
            elif self.p.get("fallback") == "nearest":
                trusted = [rf for rf in self.rfs[o] if rf.trust]
                if trusted:  # min takes the first of equals
                    rf = min(trusted, key=lambda rf: float((xn - rf.c) @ rf.D @ (xn - rf.c)))
                    y[o] = rf.predict(xn)[0] * self.norm_out[o]
        return y, conf
