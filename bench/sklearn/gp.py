"""scikit-learn's GaussianProcessRegressor on the rows `neuromotor fit` uses: one GP per
output, ARD squared-exponential kernel plus white noise on standardised inputs, targets
normalised, hyper-parameters by L-BFGS-B on the log marginal likelihood (one start).

python gp.py LOG.csv TRAIN_FRACTION -> JSON: seconds, nMSE per output on the held-out rows
"""
import json, sys, time
import numpy as np
import sklearn
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel

log, frac = sys.argv[1], float(sys.argv[2])
with open(log) as f:
    header = f.readline().strip().split(",")
data = np.loadtxt(log, delimiter=",", skiprows=1)
cols = lambda p: [i for i, h in enumerate(header) if h.rstrip("0123456789") == p]
x = data[:, cols("q") + cols("qd") + cols("qdd")]
y = data[:, cols("tau")]
cut = int(round(len(x) * frac))
xtr, ytr, xte, yte = x[:cut], y[:cut], x[cut:], y[cut:]
mu, sd = xtr.mean(0), xtr.std(0)
sd[sd < 1e-12] = 1.0
ztr, zte = (xtr - mu) / sd, (xte - mu) / sd
d = x.shape[1]
t0 = time.perf_counter()
pred = np.empty_like(yte)
for o in range(y.shape[1]):
    kernel = ConstantKernel(1.0, (np.exp(-10), np.exp(10))) * RBF(np.full(d, np.sqrt(d)), (np.exp(-3), np.exp(6))) \
        + WhiteKernel(0.01, (1e-8, 1.0))
    gp = GaussianProcessRegressor(kernel, normalize_y=True, n_restarts_optimizer=0, random_state=0)
    gp.fit(ztr, ytr[:, o])
    pred[:, o] = gp.predict(zte)
seconds = time.perf_counter() - t0
nmse = (((yte - pred) ** 2).mean(0) / yte.var(0)).tolist()
print(json.dumps({"version": sklearn.__version__, "seconds": seconds, "nmse": nmse, "train_rows": cut}))
