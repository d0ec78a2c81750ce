"""``pliss segment``: placeholder until the change-point engine lands."""

HELP = "Online Bayesian change-point detection on a CSV or .npy/.npz series."


def add_arguments(parser):
    parser.add_argument("file")


def run(args):
    raise NotImplementedError
