"""Process entry of a rollout worker (started by ``rollout.RolloutRunner``)."""

import sys

from auginsert.train.rollout import worker_main

if __name__ == "__main__":
    worker_main(sys.argv)
