"""matplotlib's pyplot on the Agg backend (figures are files; no display), imported on first use."""


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt
