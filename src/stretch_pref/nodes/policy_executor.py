"""policy_executor: runs the deployed decision trees against the live task state.

Parameters:
    state_dir (str, ""): where the last accepted deployment is kept (``deployment.json``),
        so a restarted executor resumes it; "" keeps it in memory only.
Subscriptions:
    /pref/policy (std_msgs/String, Deployment JSON, latched): accepted only if the
        structural checker finds the trees perfect and policy_id is their hash.
    /stretch/task_state (std_msgs/String, TaskState JSON, reliable stream).
Publishers:
    /stretch/interaction_params (std_msgs/String, ActiveParameters JSON, latched): one per
        task state, with the levels, their physical values and the tree paths taken; the
        safe levels while no policy is deployed.
    /pref/errors (std_msgs/String, ErrorReport JSON): refused deployments, bad states.
    /pref/status (std_msgs/String, NodeStatus JSON, latched): ready / degraded.
"""

from __future__ import annotations

import sys
from pathlib import Path

from rclpy.node import Node

from stretch_pref.contracts.runtime import Deployment, TaskState
from stretch_pref.errors import InputError
from stretch_pref.nodes.common import (
    ErrorReporter,
    JsonPublisher,
    StatusPublisher,
    declare,
    json_subscription,
    run_node,
    startup_errors,
)
from stretch_pref.policy.checker import NotDeployable
from stretch_pref.policy.executor import ExecutorCore


class PolicyExecutor(Node):
    """The executor node: thin over ExecutorCore (see the module docstring for its interface)."""

    def __init__(self) -> None:
        super().__init__("policy_executor")
        state_dir = declare(self, "state_dir", "", "directory keeping the last accepted deployment")
        store = Path(state_dir) / "deployment.json" if state_dir else None
        self.core = ExecutorCore(store)
        self.errors = ErrorReporter(self)
        self.status = StatusPublisher(self)
        self.params_pub = JsonPublisher(self, "/stretch/interaction_params")
        self._last_state: TaskState | None = None
        for problem in startup_errors(self):
            self.errors.report("parameters", problem)
        try:
            restored = self.core.restore()
            if restored is not None:
                self.get_logger().info(
                    f"resumed deployment {restored.policy_id} of request {restored.request_id}"
                )
        except (InputError, NotDeployable) as exc:
            self.errors.report(str(store), f"saved deployment not resumed: {exc}", kind="rejected")
        json_subscription(self, "/pref/policy", Deployment, self.on_deployment, self.errors)
        json_subscription(self, "/stretch/task_state", TaskState, self.on_state, self.errors)
        self.status.announce("ready", f"policy {self.core.policy_id or 'none (safe levels)'}")

    def on_deployment(self, deployment: Deployment) -> None:
        if deployment.policy_id == self.core.policy_id:
            return  # the latched copy of what we already run (e.g. after a restore)
        try:
            self.core.deploy(deployment)
        except NotDeployable as exc:
            self.errors.report(
                "/pref/policy",
                f"deployment refused: {exc}",
                kind="rejected",
                request_id=deployment.request_id,
            )
            return
        self.get_logger().info(
            f"deployed policy {deployment.policy_id} (request {deployment.request_id}, candidate {deployment.candidate})"
        )
        self.status.announce("ready", f"policy {deployment.policy_id}")
        if self._last_state is not None:
            self.params_pub.publish(self.core.answer(self._last_state))

    def on_state(self, state: TaskState) -> None:
        self._last_state = state
        self.params_pub.publish(self.core.answer(state))


def main(args: list[str] | None = None) -> int:
    return run_node(PolicyExecutor, args)


if __name__ == "__main__":
    sys.exit(main())
