"""The two tasks, the three splits and the label files: the names the simulator writes, the data
layer reads, and the losses, metrics and evaluation select by. Declared here once, so that no
layer imports another just for them.

A batch's `task` tensor holds the ids (`STEER`, `COLL`); heads, projections, outputs and metric
keys use the names (`STEER_KEY`, `COLL_KEY`; `TASK_NAMES[STEER] == STEER_KEY`).
"""

STEER = 0
COLL = 1
STEER_KEY = "steer"
COLL_KEY = "coll"
TASK_NAMES = {STEER: STEER_KEY, COLL: COLL_KEY}

TRAINING = "training"
VALIDATION = "validation"
TESTING = "testing"
SPLITS = (TRAINING, VALIDATION, TESTING)

# The DroNet/HDIN layout: an experiment folder holds one of these, which gives its task.
STEER_FILE = "sync_steering.txt"
COLL_FILE = "labels.txt"
LABEL_FILES = {STEER: STEER_FILE, COLL: COLL_FILE}
