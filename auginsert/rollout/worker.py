"""Process entry of a rollout worker (started by :class:`auginsert.rollout.RolloutRunner`)."""

import sys

from auginsert.rollout import worker_main

if __name__ == "__main__":
    worker_main(sys.argv)
