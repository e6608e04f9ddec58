"""Training of the power-curve CNN (:mod:`rodpump.diagnosis.cnn`) with PyTorch on the CPU.

PyTorch is needed only here (the optional ``cnn`` extra, ``pip install rodpump[cnn]``;
pinned to ``torch==2.13.0``; from PyPI's index pip may pick a CUDA build, the CPU build is
``pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu``).
The trained weights are exported into the model's JSON, which :mod:`rodpump.diagnosis.cnn`
evaluates with numpy alone.

Training (what :func:`fit_cnn` does):

* a validation split of 15 % of the WELLS of the training set (never samples of a training
  well): the epoch kept, the probability temperature and the abstention threshold are
  chosen on it;
* every epoch draws a fresh augmentation of each record (:func:`augment_curves`): random
  start point, white noise, a lower sampling rate, missing samples, gain and offset, so
  that the network does not learn one sensor's habits;
* AdamW, one-cycle learning rate, label smoothing 0.05, class-balanced loss weights, on
  one thread (the machine is shared).
"""

from __future__ import annotations

import time

import numpy as np

from rodpump.errors import ParameterError


def _torch():
    try:
        import torch
    except ImportError:
        raise ParameterError("--kind cnn needs PyTorch for training (pip install "
                             "'rodpump[cnn]'; the CPU build: pip install torch==2.13.0 "
                             "--index-url https://download.pytorch.org/whl/cpu); predicting with a "
                             "trained CNN needs numpy only") from None
    return torch


#: share of the augmented records whose negative power is clipped to 0 (meters that do not
#: register reverse power) and whose power is logged as its magnitude |P|
P_CLIP = 0.15
P_ABS = 0.05
#: samples a cycle of the low-rate records (30 % of the augmented records)
LOW_RATE = (8, 96)


def interval_average(p: np.ndarray, width: float) -> np.ndarray:
    """The periodic curve ``p (..., N)`` averaged over the trailing window ``width`` [-]
    (fraction of the cycle): ``q(x) = (1/w) int_{x-w}^{x} p``, what a logger that reports
    the mean power of each interval records at the interval's end.  Exact in Fourier: the
    harmonic ``k`` is multiplied by ``sinc(k w) exp(-i pi k w)``."""
    p = np.asarray(p, float)
    N = p.shape[-1]
    k = np.fft.rfftfreq(N, 1.0 / N)
    H = np.sinc(k * width) * np.exp(-1j * np.pi * k * width)
    return np.fft.irfft(np.fft.rfft(p, axis=-1) * H, n=N, axis=-1)


def augment_curves(p: np.ndarray, rng: np.random.Generator, strength: float = 1.0) -> np.ndarray:
    """A random field-like distortion of each power curve ``p (n, N)`` [W].

    Per curve: a start point anywhere in the cycle (circular shift by a fractional number
    of samples, Fourier), gain 0.9-1.1 and offset +-3 % of the range (wattmeter
    calibration), with probability 0.3 a lower sampling rate (8-96 samples a cycle: a
    1-5 samples/s logger on a 3-15 SPM well; half of them averaged over the sampling
    interval, as an energy-integrating kW logger does; linearly re-interpolated), 0.2
    missing samples (5-20 % dropped and interpolated), 0.5 white noise (0-3 % of the
    range), and last, as the meter's output stage, with probability :data:`P_CLIP` the
    negative power clipped to 0 (a meter that does not register reverse power: the
    regenerating part of the cycle reads 0) and with probability :data:`P_ABS` its
    magnitude ``|P|`` (a meter that logs apparent or unsigned power)."""
    p = np.asarray(p, float)
    n, N = p.shape
    k = np.fft.rfftfreq(N, 1.0 / N)
    sh = rng.uniform(0, N, n)
    P = np.fft.rfft(p, axis=1) * np.exp(-2j * np.pi * k[None, :] * sh[:, None] / N)
    q = np.fft.irfft(P, n=N, axis=1)
    rngp = np.ptp(q, axis=1, keepdims=True)
    q = q * rng.uniform(1 - 0.1 * strength, 1 + 0.1 * strength, (n, 1)) \
        + rng.uniform(-0.03, 0.03, (n, 1)) * strength * rngp
    ph = np.arange(N) / N
    low = np.nonzero(rng.uniform(size=n) < 0.3 * strength)[0]
    for i in low:
        m = int(rng.integers(LOW_RATE[0], LOW_RATE[1] + 1))
        qi = q[i]
        if rng.uniform() < 0.5:
            qi = interval_average(qi, 1.0 / m)
        g = np.arange(m) / m + rng.uniform(0, 1.0 / m)
        v = np.interp(g, ph, qi, period=1.0)
        q[i] = np.interp(ph, g, v, period=1.0)
    miss = np.nonzero(rng.uniform(size=n) < 0.2 * strength)[0]
    for i in miss:
        keep = rng.uniform(size=N) >= rng.uniform(0.05, 0.2)
        keep[rng.integers(N)] = True
        q[i] = np.interp(ph, ph[keep], q[i, keep], period=1.0)
    noisy = rng.uniform(size=n) < 0.5 * strength
    sig = rng.uniform(0, 0.03, n) * noisy * rngp[:, 0]
    q = q + rng.normal(size=(n, N)) * sig[:, None]
    u = rng.uniform(size=n)
    clip = u < P_CLIP * strength
    mag = (u >= P_CLIP * strength) & (u < (P_CLIP + P_ABS) * strength)
    q[clip] = np.maximum(q[clip], 0.0)
    q[mag] = np.abs(q[mag])
    return q


CHANNELS = (24, 48, 64, 96)
KERNELS = (7, 5, 5, 3)
POOLS = (2, 2, 2, 1)
HIDDEN = 96


def build_torch_net(n_classes: int, n_feat: int = 0, channels=CHANNELS,
                    kernels=KERNELS, pools=POOLS, hidden: int = HIDDEN,
                    dropout: float = 0.2):
    """The PyTorch twin of :func:`rodpump.diagnosis.cnn.forward` (training form, with batch
    norm and dropout)."""
    torch = _torch()
    nn = torch.nn

    class Net(nn.Module):
        def __init__(self):
            super().__init__()
            blocks = []
            c_in = 1
            for c, k in zip(channels, kernels, strict=True):
                blocks.append(nn.ModuleDict({
                    "conv": nn.Conv1d(c_in, c, k, padding=k // 2, padding_mode="circular"),
                    "bn": nn.BatchNorm1d(c)}))
                c_in = c
            self.blocks = nn.ModuleList(blocks)
            self.pools = tuple(pools)
            self.drop = nn.Dropout(dropout)
            self.fc1 = nn.Linear(2 * c_in + 1 + n_feat, hidden)
            self.fc2 = nn.Linear(hidden, n_classes)

        def forward(self, z, a, f=None):
            x = z[:, None, :]
            for blk, pl in zip(self.blocks, self.pools, strict=True):
                x = torch.relu(blk["bn"](blk["conv"](x)))
                if pl > 1:
                    x = torch.nn.functional.max_pool1d(x, pl)
            h = [x.mean(dim=2), x.amax(dim=2), a]
            if f is not None:
                h.append(f)
            x = torch.cat(h, dim=1)
            x = self.drop(torch.relu(self.fc1(self.drop(x))))
            return self.fc2(x)

    return Net()


def export_net(model, feat_mean=None, feat_scale=None, temperature=1.0) -> dict:
    """numpy arrays of a trained net for :func:`rodpump.diagnosis.cnn.forward` (batch norm
    folded into the convolutions: ``W' = W g / sqrt(var + eps)``,
    ``b' = (b - mean) g / sqrt(var + eps) + beta``)."""
    conv = []
    for blk in model.blocks:
        W = blk["conv"].weight.detach().double().numpy()
        b = blk["conv"].bias.detach().double().numpy()
        bn = blk["bn"]
        s = bn.weight.detach().double().numpy() / np.sqrt(bn.running_var.double().numpy()
                                                          + bn.eps)
        conv.append((W * s[:, None, None],
                     (b - bn.running_mean.double().numpy()) * s + bn.bias.detach().double().numpy()))
    dense = [(model.fc1.weight.detach().double().numpy(), model.fc1.bias.detach().double().numpy()),
             (model.fc2.weight.detach().double().numpy(), model.fc2.bias.detach().double().numpy())]
    net = {"conv": conv, "pool": list(model.pools), "dense": dense,
           "temperature": float(temperature)}
    if feat_mean is not None:
        net["feat_mean"] = np.asarray(feat_mean, float)
        net["feat_scale"] = np.asarray(feat_scale, float)
    return net


def _balanced_accuracy(y, pred, k):
    r = [np.mean(pred[y == c] == c) for c in range(k) if np.any(y == c)]
    return float(np.mean(r))


def fit_cnn(X, y, well, *, features=None, epochs: int = 40, batch: int = 128,
            lr: float = 3e-3, seed: int = 0, val_fraction: float = 0.15,
            progress=None, threads: int = 1, augment_strength: float = 1.0,
            channels=CHANNELS, hidden: int = HIDDEN) -> dict:
    """Train the CNN on power curves ``X (n, N)`` with labels ``y`` and wells ``well``.

    ``features``: a function ``X -> F`` (the SVM's power features) whose standardised
    output joins the network's head (a hybrid), or None for the curve alone.

    Returns a dict: ``net`` (numpy arrays for :func:`rodpump.diagnosis.cnn.forward`),
    ``classes``, ``val_proba``/``val_y`` (validation wells, for the abstention
    threshold), ``history`` and ``val_balanced_accuracy``."""
    torch = _torch()
    from rodpump.diagnosis.cnn import cnn_inputs, forward

    t0 = time.perf_counter()
    torch.manual_seed(seed)
    torch.set_num_threads(threads)
    rng = np.random.default_rng(seed)
    X = np.asarray(X, float)
    y = np.asarray(y).astype(str)
    well = np.asarray(well)
    classes = np.unique(y)
    k = classes.size
    yi = np.searchsorted(classes, y)
    u = np.unique(well)
    n_val = max(1, int(round(val_fraction * u.size)))
    val_w = rng.choice(u, n_val, replace=False)
    is_val = np.isin(well, val_w)
    tr = np.nonzero(~is_val)[0]
    va = np.nonzero(is_val)[0]
    if tr.size == 0 or va.size == 0:
        raise ParameterError("the CNN needs at least 2 wells (training and validation)")
    fm = fs = None
    if features is not None:
        F0 = features(X[tr])
        fm = F0.mean(axis=0)
        fs = F0.std(axis=0)
        fs = np.where(fs > 1e-12, fs, 1.0)
    net = build_torch_net(k, 0 if fm is None else fm.size, channels=channels, hidden=hidden)
    counts = np.bincount(yi[tr], minlength=k).astype(float)
    wcls = torch.tensor(counts.sum() / (k * np.maximum(counts, 1.0)), dtype=torch.float32)
    lossf = torch.nn.CrossEntropyLoss(weight=wcls, label_smoothing=0.05)
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=1e-3)
    steps = epochs * int(np.ceil(tr.size / batch))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=steps)

    def tens(p):
        z, a = cnn_inputs(p)
        out = [torch.tensor(z, dtype=torch.float32), torch.tensor(a, dtype=torch.float32)]
        if fm is not None:
            out.append(torch.tensor((features(p) - fm) / fs, dtype=torch.float32))
        return out

    best = (-1.0, None, -1)
    hist = []
    Xva = X[va]
    for ep in range(epochs):
        net.train()
        Xa = augment_curves(X[tr], rng, augment_strength)
        ins = tens(Xa)
        yt = torch.tensor(yi[tr])
        perm = torch.randperm(tr.size)
        tot = 0.0
        for s in range(0, tr.size, batch):
            b = perm[s:s + batch]
            opt.zero_grad()
            out = net(*[t[b] for t in ins])
            loss = lossf(out, yt[b])
            loss.backward()
            opt.step()
            sched.step()
            tot += float(loss.detach()) * b.numel()
        net.eval()
        with torch.no_grad():
            logits = net(*tens(Xva)).numpy()
        ba = _balanced_accuracy(yi[va], logits.argmax(axis=1), k)
        hist.append({"epoch": ep + 1, "loss": tot / tr.size, "val_balanced_accuracy": ba})
        if progress:
            progress(f"cnn epoch {ep + 1}/{epochs}: loss {tot / tr.size:.3f}, validation "
                     f"balanced accuracy (other wells) {ba:.3f} "
                     f"({time.perf_counter() - t0:.0f} s)")
        if ba >= best[0] and ep >= epochs // 2:
            best = (ba, {kk: v.detach().clone() for kk, v in net.state_dict().items()}, ep + 1)
    net.load_state_dict(best[1])
    net.eval()
    with torch.no_grad():
        logits = net(*tens(Xva)).double().numpy()
    # temperature: the one minimising the validation log-loss
    temps = np.exp(np.linspace(np.log(0.3), np.log(5.0), 41))

    def nll(T):
        z = logits / T
        z = z - z.max(axis=1, keepdims=True)
        lp = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
        return -float(np.mean(lp[np.arange(va.size), yi[va]]))

    T = float(temps[np.argmin([nll(t) for t in temps])])
    exp = export_net(net, fm, fs, T)
    Fva = features(Xva) if features is not None else None
    Pva = forward(exp, Xva, Fva)
    return {"net": exp, "classes": [str(c) for c in classes], "val_proba": Pva,
            "val_y": y[va], "val_wells": int(n_val), "history": hist, "best_epoch": best[2],
            "val_balanced_accuracy": _balanced_accuracy(yi[va], Pva.argmax(axis=1), k),
            "temperature": T, "fit_time_s": round(time.perf_counter() - t0, 1)}
