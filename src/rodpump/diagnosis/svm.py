"""The seed's SVM (section 2.5.2) with calibrated probabilities.

:class:`CalibratedSVC` is an RBF soft-margin ``SVC`` (one-vs-one, Eqs. (2.17)-(2.24)) whose
pairwise decision values are calibrated by Platt scaling (a sigmoid per class pair, fitted
on out-of-fold decision values) and coupled into class probabilities by the method of Wu,
Lin and Weng (2004) - what libsvm's ``-b 1`` does, done here explicitly (scikit-learn 1.9
deprecates ``SVC(probability=True)``) and in the same form that
:class:`rodpump.diagnosis.runtime.CompactModel` evaluates with numpy alone.
"""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.model_selection import StratifiedKFold
from sklearn.svm import SVC

from rodpump.diagnosis.coupling import multiclass_probability, pairwise_probabilities


def _platt(f: np.ndarray, t: np.ndarray) -> tuple[float, float]:
    """Platt's sigmoid P(t=1|f) = 1/(1+exp(A f + B)) by Newton's method with Platt's
    target smoothing (Lin, Lin, Weng 2007 algorithm)."""
    n1 = float(np.sum(t))
    n0 = float(t.size - n1)
    hi, lo = (n1 + 1) / (n1 + 2), 1 / (n0 + 2)
    y = np.where(t > 0, hi, lo)
    A, B = 0.0, float(np.log((n0 + 1) / (n1 + 1)))
    sigma = 1e-12

    def obj(A, B):
        z = A * f + B
        return float(np.sum(np.where(z >= 0, y * z + np.log1p(np.exp(-z)),
                                     (y - 1) * z + np.log1p(np.exp(z)))))

    fval = obj(A, B)
    for _ in range(100):
        z = A * f + B
        p = np.where(z >= 0, np.exp(-z) / (1 + np.exp(-z)), 1 / (1 + np.exp(z)))
        q = 1 - p
        d2 = p * q
        h11 = sigma + np.sum(f * f * d2)
        h22 = sigma + np.sum(d2)
        h21 = np.sum(f * d2)
        d1 = y - p
        g1 = np.sum(f * d1)
        g2 = np.sum(d1)
        if abs(g1) < 1e-5 and abs(g2) < 1e-5:
            break
        det = h11 * h22 - h21 * h21
        dA = -(h22 * g1 - h21 * g2) / det
        dB = -(-h21 * g1 + h11 * g2) / det
        gd = g1 * dA + g2 * dB
        step = 1.0
        while step >= 1e-10:
            nA, nB = A + step * dA, B + step * dB
            nf = obj(nA, nB)
            if nf < fval + 1e-4 * step * gd:
                A, B, fval = nA, nB, nf
                break
            step /= 2
        else:
            break
    return float(A), float(B)


class CalibratedSVC(ClassifierMixin, BaseEstimator):
    """RBF SVM, one-vs-one, with Platt-calibrated pairwise probabilities.

    Parameters
    ----------
    C : float       soft-margin penalty of Eq. (2.21).
    gamma : float or "scale"   RBF kernel width.
    cv : int        folds of the internal cross-validation for the Platt fit.
    """

    def __init__(self, C: float = 30.0, gamma="scale", cv: int = 3, random_state: int = 0):
        self.C = C
        self.gamma = gamma
        self.cv = cv
        self.random_state = random_state

    def _svc(self):
        return SVC(kernel="rbf", C=self.C, gamma=self.gamma, decision_function_shape="ovo",
                   cache_size=200)

    def fit(self, X, y, sample_weight=None):
        """Fit; ``sample_weight`` (optional) weighs each sample's margin penalty (C w_i), in
        the SVM and in the folds of the Platt fit (the sigmoids themselves unweighted)."""
        X = np.asarray(X, float)
        y = np.asarray(y)
        w = None if sample_weight is None else np.asarray(sample_weight, float)
        self.svc_ = self._svc().fit(X, y, sample_weight=w)
        self.classes_ = self.svc_.classes_
        k = len(self.classes_)
        # out-of-fold decision values for the sigmoids
        dec = np.zeros((X.shape[0], k * (k - 1) // 2))
        counts = np.unique(y, return_counts=True)[1]
        folds = max(2, min(self.cv, int(np.min(counts))))
        # a handful of samples (a user's few field cards): no fold split when every state
        # has one sample (StratifiedKFold refuses it), and where a fold's training part
        # holds one state only, the full SVM's (in-sample) decision values, as below for
        # a fold that lacks a state
        splits = (list(StratifiedKFold(folds, shuffle=True, random_state=self.random_state)
                       .split(X, y)) if int(np.max(counts)) >= folds else [])
        if not splits:
            dec[:] = self.svc_.decision_function(X).reshape(X.shape[0], -1)
        for tr, te in splits:
            if len(np.unique(y[tr])) < 2:
                dec[te] = self.svc_.decision_function(X[te]).reshape(len(te), -1)
                continue
            m = self._svc().fit(X[tr], y[tr], sample_weight=None if w is None else w[tr])
            # (two classes: libsvm returns one column as a 1-D array)
            if len(m.classes_) != k:
                dec[te] = self.svc_.decision_function(X[te]).reshape(len(te), -1)
                continue
            dec[te] = m.decision_function(X[te]).reshape(len(te), -1)
        self.probA_ = np.zeros(dec.shape[1])
        self.probB_ = np.zeros(dec.shape[1])
        p = 0
        for i in range(k):
            for j in range(i + 1, k):
                sel = (y == self.classes_[i]) | (y == self.classes_[j])
                self.probA_[p], self.probB_[p] = _platt(dec[sel, p],
                                                        (y[sel] == self.classes_[i]).astype(float))
                p += 1
        return self

    def decision_function(self, X):
        return self.svc_.decision_function(np.asarray(X, float))

    def predict_proba(self, X):
        dec = self.decision_function(X)
        if dec.ndim == 1:
            dec = dec[:, None]
        r = pairwise_probabilities(dec, self.probA_, self.probB_, len(self.classes_))
        return multiclass_probability(r)

    def predict(self, X):
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
