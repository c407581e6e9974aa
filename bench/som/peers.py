"""MiniSom (on-line) and somoclu (batch) on the data and initial weights neuromotor wrote, with
the same schedules; CPU time of the training call, minimum over repetitions; and the
quantization and topographic error of every result computed here by one function."""
import json
import sys
import time

import numpy as np

mode, build = sys.argv[1], sys.argv[2]
data = np.loadtxt(f"{build}/data.csv", delimiter=",")
init = np.loadtxt(f"{build}/init_{mode}.csv", delimiter=",")
ours = np.loadtxt(f"{build}/ours_{mode}.csv", delimiter=",")
side = int(round(np.sqrt(len(init))))


def metrics(w):
    """Quantization error and 8-neighbour topographic error on a square rows × cols lattice."""
    w = w.reshape(side * side, -1)
    qe, te = 0.0, 0
    test = data[::6]
    for x in test:
        d = ((w - x) ** 2).sum(axis=1)
        b, s = np.argsort(d)[:2]
        qe += np.sqrt(d[b])
        (r1, c1), (r2, c2) = divmod(b, side), divmod(s, side)
        te += max(abs(r1 - r2), abs(c1 - c2)) > 1
    return qe / len(test), te / len(test)


out = {"mode": mode, "ours": dict(zip(("qe", "te"), metrics(ours)))}
if mode == "online":
    from minisom import MiniSom

    best = float("inf")
    for _ in range(3):
        som = MiniSom(side, side, 4, sigma=3.0, learning_rate=0.5, decay_function="asymptotic_decay",
                      sigma_decay_function="asymptotic_decay", neighborhood_function="gaussian", random_seed=1)
        som._weights = init.reshape(side, side, 4).copy()
        t = time.process_time()
        som.train(data, len(data), random_order=False)
        best = min(best, time.process_time() - t)
    out["peer"] = {"lib": "MiniSom", "seconds": best, **dict(zip(("qe", "te"), metrics(som.get_weights())))}
else:
    import somoclu

    best = float("inf")
    for _ in range(2):
        som = somoclu.Somoclu(side, side, initialcodebook=init.astype(np.float32).copy(), compactsupport=False,
                              neighborhood="gaussian", std_coeff=0.5)
        t = time.process_time()
        som.train(data.astype(np.float32), epochs=10, radius0=25, radiusN=1, radiuscooling="linear",
                  scale0=1.0, scaleN=1.0, scalecooling="linear")
        best = min(best, time.process_time() - t)
    cb = som.codebook.reshape(side * side, 4)
    # somoclu's codebook is column-major over its (n_rows, n_columns) grid.
    out["peer"] = {"lib": "somoclu", "seconds": best, **dict(zip(("qe", "te"), metrics(cb)))}
print(json.dumps(out))
