"""PNG plots of a run's summary (matplotlib, Agg backend: no display needed)."""
from __future__ import annotations

from pathlib import Path


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def per_object_success(summary: dict, out: Path, title: str = "") -> Path:
    """Horizontal bars: success rate per object, with counts."""
    plt = _plt()
    per = summary["per_object"]
    names = sorted(per, key=lambda n: (per[n]["success_rate"] or 0.0, n))
    rates = [100.0 * (per[n]["success_rate"] or 0.0) for n in names]
    fig, ax = plt.subplots(figsize=(7, 1.2 + 0.22 * len(names)))
    colors = ["#2b7bba" if r >= 80 else "#e08a2c" if r >= 50 else "#c23b3b" for r in rates]
    ax.barh(range(len(names)), rates, color=colors)
    ax.set_yticks(range(len(names)), [f"{n} ({per[n]['success']}/{per[n]['trials']})" for n in names], fontsize=8)
    ax.set_xlim(0, 100)
    ax.set_xlabel("grasp success (%)")
    ax.set_title(title or "Success per object", fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def mu_curves(summary: dict, out: Path, title: str = "") -> Path:
    """Success, damage and drop rates against mu."""
    plt = _plt()
    per = summary["per_mu"]
    mus = sorted(per, key=float)
    x = [float(m) for m in mus]
    fig, ax = plt.subplots(figsize=(6, 4))
    for key, label, style in (("success", "success", "o-"), ("damage", "damage", "s--"), ("drop", "drop", "^:"),
                              ("slip", "slip", "v-.")):
        ax.plot(x, [100.0 * per[m].get(key, 0) / max(per[m]["trials"], 1) for m in mus], style, label=label)
    ax.set_xlabel("mu (w_c = mu * w_o)")
    ax.set_ylabel("share of grasps (%)")
    ax.set_xticks(x)
    ax.set_ylim(-2, 102)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(title or "mu sweep", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def clutter_episodes(summary: dict, out: Path, title: str = "") -> Path:
    """Grasp success rate and declutter rate of each episode."""
    plt = _plt()
    rows = summary["episodes"]
    x = range(len(rows))
    fig, ax = plt.subplots(figsize=(max(6, 0.35 * len(rows) + 2), 4))
    w = 0.4
    ax.bar([i - w / 2 for i in x], [100.0 * (r["grasp_success_rate"] or 0.0) for r in rows], w, label="grasp success")
    ax.bar([i + w / 2 for i in x], [100.0 * (r["declutter_rate"] or 0.0) for r in rows], w, label="declutter")
    ax.set_xticks(list(x), [r["id"] for r in rows], rotation=90, fontsize=7)
    ax.set_ylim(0, 105)
    ax.set_ylabel("%")
    ax.legend(loc="lower right")
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(title or "Clutter episodes", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
