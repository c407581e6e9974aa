"""PyTorch side of bench/pytorch/fit.sh: full-batch training of the inverse-dynamics MLP of
`neuromotor fit --method mlp` on every row of a log, the protocol of
crates/invdyn/examples/time_fit.rs: inputs q, qd, qdd standardised per column, targets divided
by their standard deviation, 3 dof -> 32 -> 32 tanh -> outputs with biases, Xavier-uniform
hidden weights, zero output layer, Adam at 0.003, float64, one thread. Prints JSON with the time
per iteration (minimum over repetitions) and the normalised training error after training.

    python batch_fit.py LOG.csv ITERATIONS REPS
"""
import csv
import json
import re
import sys
import time

import torch

torch.set_num_threads(1)
torch.set_default_dtype(torch.float64)


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    head = rows[0]

    def cols(prefix):
        found = sorted(
            ((int(m.group(1)), i) for i, h in enumerate(head) if (m := re.fullmatch(prefix + r"(\d+)", h))),
        )
        return [i for _, i in found]

    xi = cols("q") + cols("qd") + cols("qdd")
    yi = cols("tau")
    x = torch.tensor([[float(r[i]) for i in xi] for r in rows[1:]])
    y = torch.tensor([[float(r[i]) for i in yi] for r in rows[1:]])
    return x, y


def main():
    path, iterations, reps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    x, y = read(path)
    xs = (x - x.mean(0)) / x.std(0, correction=0)
    sd = y.std(0, correction=0)
    yc = (y - y.mean(0)) / sd
    best, last = float("inf"), float("nan")
    for rep in range(reps):
        torch.manual_seed(rep + 1)
        net = torch.nn.Sequential(
            torch.nn.Linear(x.shape[1], 32),
            torch.nn.Tanh(),
            torch.nn.Linear(32, 32),
            torch.nn.Tanh(),
            torch.nn.Linear(32, y.shape[1]),
        )
        for layer in (net[0], net[2]):
            torch.nn.init.xavier_uniform_(layer.weight)
            torch.nn.init.zeros_(layer.bias)
        torch.nn.init.zeros_(net[4].weight)
        torch.nn.init.zeros_(net[4].bias)
        opt = torch.optim.Adam(net.parameters(), lr=3e-3)
        t = time.perf_counter()
        for _ in range(iterations):
            opt.zero_grad()
            loss = ((net(xs) - yc) ** 2).mean()
            loss.backward()
            opt.step()
        best = min(best, (time.perf_counter() - t) * 1e9 / iterations)
        with torch.no_grad():
            last = float(((net(xs) - yc) ** 2).mean())
    print(json.dumps({"lib": "torch", "version": torch.__version__, "rows": x.shape[0],
                      "iteration_ns": round(best), "train_nmse": last}))


if __name__ == "__main__":
    main()
