#!/usr/bin/env python3
"""PyTorch reference for bench_dqn: the same 16-128-64-32-32-10 LeakyReLU network, one thread.

    python3 bench/torch_dqn.py            # forward (1 state), batch-64 Double-DQN update, 20,000 updates

Mirrors plugins/dqn/nn/mlp.cpp: Adam (lr 1e-3), smooth L1 (Huber) loss, double-Q target,
target network copied every 10 updates. Needs python3-torch (Debian) or pip torch.
"""
import time

import torch
import torch.nn as nn

torch.set_num_threads(1)
torch.manual_seed(1)


def mlp():
    return nn.Sequential(nn.Linear(16, 128), nn.LeakyReLU(0.01), nn.Linear(128, 64), nn.LeakyReLU(0.01),
                         nn.Linear(64, 32), nn.LeakyReLU(0.01), nn.Linear(32, 32), nn.LeakyReLU(0.01),
                         nn.Linear(32, 10))


def timeit(fn, n):
    for _ in range(min(100, n)):
        fn()
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


policy, target = mlp(), mlp()
target.load_state_dict(policy.state_dict())
opt = torch.optim.Adam(policy.parameters(), lr=1e-3)
x1 = torch.randn(1, 16)
s, s2 = torch.rand(64, 16), torch.rand(64, 16)
a = torch.randint(0, 10, (64, 1))
r = torch.rand(64)
disc = torch.full((64,), 0.25)
steps = [0]


def forward():
    with torch.no_grad():
        policy(x1)


def update():
    with torch.no_grad():
        best = policy(s2).argmax(1, keepdim=True)
        y = r + disc * target(s2).gather(1, best).squeeze(1)
    q = policy(s).gather(1, a).squeeze(1)
    loss = nn.functional.smooth_l1_loss(q, y)
    opt.zero_grad()
    loss.backward()
    opt.step()
    steps[0] += 1
    if steps[0] % 10 == 0:
        target.load_state_dict(policy.state_dict())


print(f"torch {torch.__version__}, threads {torch.get_num_threads()}, {torch.__config__.parallel_info().splitlines()[0]}")
print(f"forward, 1 state      {timeit(forward, 20000) * 1e6:8.1f} us")
print(f"update, batch 64      {timeit(update, 2000) * 1e6:8.1f} us")
t = time.perf_counter()
for _ in range(20000):
    update()
print(f"20,000 updates        {time.perf_counter() - t:8.2f} s")
