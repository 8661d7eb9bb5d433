#!/usr/bin/python3
"""The peer of bench/sac_bench and bench/iq_learn_bench: one off-policy
gradient update as a plain PyTorch program writes it, on Debian's
python3-torch with one torch and one BLAS thread.
  sac: CleanRL's sac_continuous_action (two separate critic MLPs, a squashed
       Gaussian actor, autotuned temperature, torch.optim.Adam, Polyak
       targets);
  iq:  conditional IQ-Learn with the v0 objective and the chi^2 regulariser
       on an online and an expert batch, then the SAC actor step at a fixed
       temperature (as vte/rl/iq_learn.cc).

Prints one line per case, `peer <env> <batch> <updates/s>`, for the C++
benchmark to set beside its own figure:
  bench/off_policy_pytorch_peer.py --algo sac|iq [--cases Hopper:11:3:256,...]
      [--clock wall|cpu]
"""
import argparse
import os
import time

# one BLAS thread, as sac_bench: Debian's torch sends Linear to OpenBLAS,
# whose pool torch.set_num_threads does not control (read at load time)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import torch  # noqa: E402
from torch import nn  # noqa: E402
import torch.nn.functional as F  # noqa: E402

LOG_STD_MIN, LOG_STD_MAX = -5.0, 2.0


class Critic(nn.Module):
    def __init__(self, obs, act, hidden):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(obs + act, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU(),
                                 nn.Linear(hidden, 1))

    def forward(self, x, a):
        return self.net(torch.cat([x, a], 1))


class Actor(nn.Module):
    def __init__(self, obs, act, hidden):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(obs, hidden), nn.ReLU(),
                                 nn.Linear(hidden, hidden), nn.ReLU())
        self.mean = nn.Linear(hidden, act)
        self.log_std = nn.Linear(hidden, act)

    def get_action(self, x):
        h = self.net(x)
        mean = self.mean(h)
        log_std = torch.clamp(self.log_std(h), LOG_STD_MIN, LOG_STD_MAX)
        normal = torch.distributions.Normal(mean, log_std.exp())
        u = normal.rsample()
        action = torch.tanh(u)
        log_prob = normal.log_prob(u) - torch.log(1 - action.pow(2) + 1e-6)
        return action, log_prob.sum(1, keepdim=True)


class Sac:
    def __init__(self, obs, act, hidden=256, lr=3e-4, gamma=0.99, tau=0.005):
        self.actor = Actor(obs, act, hidden)
        self.qf1, self.qf2 = Critic(obs, act, hidden), Critic(obs, act, hidden)
        self.qf1_target, self.qf2_target = (Critic(obs, act, hidden),
                                            Critic(obs, act, hidden))
        self.qf1_target.load_state_dict(self.qf1.state_dict())
        self.qf2_target.load_state_dict(self.qf2.state_dict())
        self.q_opt = torch.optim.Adam(
            list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=lr)
        self.target_entropy = -float(act)
        self.log_alpha = torch.zeros(1, requires_grad=True)
        self.alpha_opt = torch.optim.Adam([self.log_alpha], lr=lr)
        self.gamma, self.tau = gamma, tau

    def update(self, obs, actions, rewards, next_obs, dones):
        alpha = self.log_alpha.exp().item()
        with torch.no_grad():
            next_a, next_logp = self.actor.get_action(next_obs)
            next_q = torch.min(self.qf1_target(next_obs, next_a),
                               self.qf2_target(next_obs, next_a)) - alpha * next_logp
            target = rewards + (1 - dones) * self.gamma * next_q
        q1, q2 = self.qf1(obs, actions), self.qf2(obs, actions)
        q_loss = F.mse_loss(q1, target) + F.mse_loss(q2, target)
        self.q_opt.zero_grad()
        q_loss.backward()
        self.q_opt.step()

        pi, logp = self.actor.get_action(obs)
        min_q = torch.min(self.qf1(obs, pi), self.qf2(obs, pi))
        actor_loss = (alpha * logp - min_q).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()

        with torch.no_grad():
            _, logp = self.actor.get_action(obs)
        alpha_loss = (-self.log_alpha.exp() * (logp + self.target_entropy)).mean()
        self.alpha_opt.zero_grad()
        alpha_loss.backward()
        self.alpha_opt.step()

        with torch.no_grad():
            for net, target_net in ((self.qf1, self.qf1_target),
                                    (self.qf2, self.qf2_target)):
                for p, tp in zip(net.parameters(), target_net.parameters()):
                    tp.data.copy_(self.tau * p.data + (1 - self.tau) * tp.data)
        return q_loss.item(), actor_loss.item()


class IqLearn:
    COND = 10  # the conditioning width of the benchmark (an embedding)

    def __init__(self, obs, act, hidden=256, lr=3e-5, gamma=0.99, tau=0.005,
                 temperature=1e-12, alpha=0.5):
        x = obs + self.COND
        self.actor = Actor(x, act, hidden)
        self.qf1, self.qf2 = Critic(x, act, hidden), Critic(x, act, hidden)
        self.qf1_target, self.qf2_target = Critic(x, act, hidden), Critic(x, act, hidden)
        self.qf1_target.load_state_dict(self.qf1.state_dict())
        self.qf2_target.load_state_dict(self.qf2.state_dict())
        self.q_opt = torch.optim.Adam(
            list(self.qf1.parameters()) + list(self.qf2.parameters()), lr=lr)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=lr)
        self.gamma, self.tau, self.temp, self.alpha = gamma, tau, temperature, alpha

    def update(self, online, expert):
        obs, actions, _, next_obs, dones, cond = [torch.cat([p, e]) for p, e in
                                                  zip(online, expert)]
        x, next_x = torch.cat([obs, cond], 1), torch.cat([next_obs, cond], 1)
        is_expert = torch.zeros(x.shape[0], dtype=torch.bool)
        is_expert[online[0].shape[0]:] = True
        with torch.no_grad():
            next_a, next_logp = self.actor.get_action(next_x)
            next_v = torch.min(self.qf1_target(next_x, next_a),
                               self.qf2_target(next_x, next_a)) - self.temp * next_logp
            a_now, logp_now = self.actor.get_action(x)
        y = self.gamma * (1 - dones) * next_v
        v = torch.min(self.qf1(x, a_now), self.qf2(x, a_now)) - self.temp * logp_now
        loss = 0
        for q in (self.qf1(x, actions), self.qf2(x, actions)):
            reward = q - y
            loss = loss + (-reward[is_expert].mean()
                           + (1 - self.gamma) * v[is_expert].mean()
                           + reward.pow(2).mean() / (4 * self.alpha)) / 2
        self.q_opt.zero_grad()
        loss.backward()
        self.q_opt.step()

        pi, logp = self.actor.get_action(x)
        min_q = torch.min(self.qf1(x, pi), self.qf2(x, pi))
        actor_loss = (self.temp * logp - min_q).mean()
        self.actor_opt.zero_grad()
        actor_loss.backward()
        self.actor_opt.step()

        with torch.no_grad():
            for net, target_net in ((self.qf1, self.qf1_target),
                                    (self.qf2, self.qf2_target)):
                for p, tp in zip(net.parameters(), target_net.parameters()):
                    tp.data.copy_(self.tau * p.data + (1 - self.tau) * tp.data)
        return loss.item(), actor_loss.item()


def rate(algo, obs, act, batch, seconds, clock):
    torch.manual_seed(0)
    size = 10000

    def buffer():
        return (torch.randn(size, obs), torch.rand(size, act) * 2 - 1,
                torch.randn(size, 1), torch.randn(size, obs),
                (torch.rand(size, 1) < 0.01).float(),
                torch.randn(size, IqLearn.COND))

    def sample(data):
        i = torch.randint(0, size, (batch,))
        return [d[i] for d in data]

    if algo == "sac":
        learner, online = Sac(obs, act), buffer()

        def step():
            learner.update(*sample(online)[:5])
    else:
        learner, online, expert = IqLearn(obs, act), buffer(), buffer()

        def step():
            learner.update(sample(online), sample(expert))

    for _ in range(50):
        step()
    rates = []
    for _ in range(5):
        n, t0 = 0, clock()
        while clock() - t0 < seconds:
            step()
            n += 1
        rates.append(n / (clock() - t0))
    return sorted(rates)[len(rates) // 2]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algo", choices=("sac", "iq"), default="sac")
    parser.add_argument("--cases", default="Hopper:11:3:256,Walker2d:17:6:256,"
                        "Hopper:11:3:128,Walker2d:17:6:128,"
                        "Hopper:11:3:64,Walker2d:17:6:64",
                        help="env:obs_dim:act_dim:batch, comma separated")
    parser.add_argument("--seconds", type=float, default=1.0,
                        help="length of each of the 5 timed repeats")
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                        help="wall time, or this thread's CPU time (less "
                        "disturbed by other jobs on the cores)")
    args = parser.parse_args()
    torch.set_num_threads(1)
    for case in args.cases.split(","):
        env, obs, act, batch = case.split(":")
        clock = time.perf_counter if args.clock == "wall" else time.thread_time
        ups = rate(args.algo, int(obs), int(act), int(batch), args.seconds, clock)
        print("peer %s %s %.1f" % (env, batch, ups), flush=True)


if __name__ == "__main__":
    main()
