"""The report's plots (matplotlib): tests and ns per query against the step length, and the load
test's latency CDF and saturation ramps."""

from benchreport.paper import CALIBRATION_R, PAPER_TABLE4
from benchreport.data import LOCATOR_ORDER, UNCOUNTED


def colour(locator):
    """One colour per locator across every plot."""
    return f"C{LOCATOR_ORDER.index(locator)}" if locator in LOCATOR_ORDER else "k"


def plot_tests(data, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    panels = []
    for kind in ("tin", "dem"):
        sizes = data.sizes(kind=kind)
        if sizes:
            panels.append((kind, data.paper_size() if data.paper_size() in sizes else sizes[0]))
            if sizes[-1] != panels[-1][1]:
                panels.append((kind, sizes[-1]))
    if not panels:
        return False
    columns = 2
    rows = (len(panels) + 1) // 2
    figure, axes = plt.subplots(rows, columns, figsize=(12, 4.6 * rows), squeeze=False)
    for axis, (kind, size) in zip(axes.flat, panels):
        for loc in data.locators:
            if loc in UNCOUNTED:
                continue
            points = [(r, data.value(kind, size, loc, r, "tests_per_query")) for r in data.ratios]
            points = [(r, v) for r, v in points if v]
            if points:
                axis.plot(*zip(*points), "o-", color=colour(loc), label=loc, markersize=4)
        floor = [(r, data.value(kind, size, "nas", r, "floor_tests_per_query"))
                 for r in data.ratios]
        floor = [(r, v) for r, v in floor if v]
        if floor:
            axis.plot(*zip(*floor), "k--", linewidth=2, label="crossing floor")
        paper = PAPER_TABLE4[kind].get(size)
        if paper:
            axis.axhline(paper, color="grey", linestyle=":",
                         label=f"paper, Table 4 ({paper}; its R unknown)")
        name = data.get(kind, size, "nas", data.ratios[0])["terrain"]
        axis.set_title(f"{name}")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xlabel("step ratio R (step / mean edge length, log)")
        axis.set_ylabel("point-in-triangle tests per query (log)")
        axis.grid(True, which="both", alpha=0.3)
        axis.legend(fontsize=7)
    for axis in list(axes.flat)[len(panels):]:
        axis.set_visible(False)
    figure.suptitle("Tests per query against step length")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True


def plot_time(data, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ratios = []
    for wanted in (CALIBRATION_R, 1):
        r = data.ratio_near(wanted)
        if r is not None and r not in ratios:
            ratios.append(r)
    if not ratios:
        return False
    figure, axes = plt.subplots(len(ratios), 2, figsize=(12, 4.6 * len(ratios)), squeeze=False)
    for row, r in enumerate(ratios):
        for col, kind in enumerate(("dem", "tin")):
            axis = axes[row][col]
            for loc in data.locators:
                points = [(data.get(kind, s, loc, r)["triangles"],
                           data.value(kind, s, loc, r, "ns_per_query"))
                          for s in data.sizes(kind=kind) if data.get(kind, s, loc, r)]
                if points:
                    axis.plot(*zip(*points), "o-", color=colour(loc), label=loc, markersize=4)
            axis.set_xscale("log")
            axis.set_yscale("log")
            axis.set_title(f"{kind.upper()} ({data.primary}), R = {r:g}")
            axis.set_xlabel("triangles (log)")
            axis.set_ylabel("ns per query, median (log)")
            axis.grid(True, which="both", alpha=0.3)
            axis.legend(fontsize=7)
    figure.suptitle("Time per query against terrain size")
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True


def plot_loadtest(loadtest, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    scenarios = loadtest.get("scenarios", [])
    if not scenarios:
        return False
    ramps = bool(loadtest.get("saturation"))
    figure, axes = plt.subplots(2 if ramps else 1, 2, figsize=(12, 8.4 if ramps else 4.2),
                                squeeze=False)
    (left, right) = axes[0]
    if ramps:
        import loadtest as loadtest_script  # the ramps are drawn as scripts/loadtest draws them
        loadtest_script.plot_ramps(axes[1][0], axes[1][1], loadtest)
    names = [s["name"] for s in scenarios]
    xs = range(len(names))
    service = [s["service"]["throughput_per_s"] for s in scenarios]
    ceiling = [s.get("ceiling", {}).get("throughput_per_s", 0) for s in scenarios]
    left.bar([x - 0.2 for x in xs], service, 0.4, label="tf-server")
    left.bar([x + 0.2 for x in xs], ceiling, 0.4, label="null service (ceiling)")
    left.set_xticks(list(xs), names)
    left.set_yscale("log")
    left.set_ylabel("answered updates per second (log)")
    left.set_title("Throughput per scenario")
    left.legend(fontsize=8)
    for key, offset, label in (("p50", -0.3, "p50"), ("p99", -0.1, "p99"),
                               ("p999", 0.1, "p99.9"), ("max", 0.3, "max")):
        right.bar([x + offset for x in xs],
                  [s["service"]["latency_us"][key] / 1000 for s in scenarios], 0.2, label=label)
    right.set_xticks(list(xs), names)
    right.set_yscale("log")
    right.set_ylabel("round trip per update, ms (log)")
    right.set_title("tf-server latency per scenario")
    right.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
    return True
