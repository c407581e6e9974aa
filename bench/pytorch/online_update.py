"""PyTorch side of the on-line update comparison: the Newton–Xu per-joint network
5 → 13 → 20 → 1 (tanh hidden layers, biases, linear output) in float64 on the CPU with one
thread, one sample per update (forward, squared-error loss, backward, SGD step), the same
inputs as neuromotor's `time_online` example. Mean over UPDATES updates, minimum over REPS."""
import json
import math
import sys
import time

import torch

updates = int(sys.argv[1]) if len(sys.argv) > 1 else 20000
reps = int(sys.argv[2]) if len(sys.argv) > 2 else 5
torch.set_num_threads(1)
torch.manual_seed(1)
net = torch.nn.Sequential(
    torch.nn.Linear(5, 13), torch.nn.Tanh(), torch.nn.Linear(13, 20), torch.nn.Tanh(), torch.nn.Linear(20, 1)
).double()
opt = torch.optim.SGD(net.parameters(), lr=1e-4)
xs = []
for i in range(updates):
    t = i * 0.01
    xs.append(torch.tensor([[math.sin(t) * 0.5, math.cos(t) * 0.5, math.sin(2 * t) * 0.3, 0.1, -0.2]], dtype=torch.float64))
targets = [0.5 * x[0, 0] for x in xs]

best = float("inf")
for _ in range(reps):
    t0 = time.perf_counter()
    for x, tgt in zip(xs, targets):
        opt.zero_grad(set_to_none=False)
        y = net(x)
        loss = ((y - tgt) ** 2).sum()
        loss.backward()
        opt.step()
    best = min(best, (time.perf_counter() - t0) * 1e9 / updates)
print(json.dumps({"lib": "pytorch", "version": torch.__version__, "update_ns": round(best, 1)}))
