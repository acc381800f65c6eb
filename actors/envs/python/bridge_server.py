#!/usr/bin/python3
"""Serves one environment object to an unthrottle actor (see README.md beside this file).

The actor (actors/envs/python/python_env.h) starts this script as

    python3 bridge_server.py --fd 3 --proto-dir <build>/python

with one end of a connected socket on file descriptor 3, and speaks first. Every message
is one frame: a 4-byte little-endian length, then a serialised unthrottle.bridge.Request
(to this process) or unthrottle.bridge.Response (from it), proto/unthrottle/bridge.proto.
The first request is Open; then Reset, Step and finally Close, each answered once. A
request that raises, or an answer that breaks the interface, is answered with an Error and
ends this process: the object is in an unknown state.

The served object needs Gymnasium's interface and nothing from Gymnasium itself:
observation_space.shape, action_space.low / .high, reset(seed=...) -> (obs, info) and
step(action) -> (obs, reward, terminated, truncated, info); optionally close(),
spec.max_episode_steps or max_episode_steps, and an evaluation set of its own:
evaluation_episodes (an int) with reset_evaluation(index) -> (obs, info).

Dependencies: the standard library and protobuf. When the served object's code has imported
numpy, the action is passed as a numpy array of the action space's shape and dtype, as
Gymnasium environments expect; otherwise as a list of floats (numpy is not imported here,
which keeps the start-up of environments without it short).
"""

import importlib
import json
import socket
import struct
import sys
import traceback

MAX_FRAME_BYTES = 64 << 20


class InterfaceError(Exception):
    """The served object does not behave as the interface above says."""


def read_exactly(sock, size):
    """Returns `size` bytes, or None when the peer closed before the first one."""
    data = bytearray()
    while len(data) < size:
        chunk = sock.recv(size - len(data))
        if not chunk:
            if data:
                raise EOFError("the actor closed the socket in the middle of a frame")
            return None
        data.extend(chunk)
    return bytes(data)


def read_request(sock, bridge_pb2):
    header = read_exactly(sock, 4)
    if header is None:
        return None
    (size,) = struct.unpack("<I", header)
    if size > MAX_FRAME_BYTES:
        raise EOFError(f"a frame of {size} bytes is over the limit of {MAX_FRAME_BYTES}")
    request = bridge_pb2.Request()
    request.ParseFromString(read_exactly(sock, size) or b"")
    return request


def write_response(sock, response):
    data = response.SerializeToString()
    sock.sendall(struct.pack("<I", len(data)) + data)


def flatten(value, what):
    """The numbers of a scalar, a (nested) sequence or an array, in row-major order."""
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        flat = []
        for item in value:
            flat.extend(flatten(item, what))
        return flat
    if isinstance(value, (bool, int, float)):
        return [float(value)]
    raise InterfaceError(
        f"{what} must be numbers or arrays of numbers, got {type(value).__name__}")


def step_limit(env):
    spec = getattr(env, "spec", None)
    limit = getattr(spec, "max_episode_steps", None) if spec is not None else None
    if limit is None:
        limit = getattr(env, "max_episode_steps", None)
    return int(limit) if limit else 0


class Served:
    """The object named by an Open request, and the conversions around its calls."""

    def __init__(self, request):
        for folder in reversed(request.path):
            sys.path.insert(0, folder)
        module = importlib.import_module(request.module)
        factory = getattr(module, request.callable, None)
        if factory is None:
            raise InterfaceError(
                f"module '{request.module}' ({module.__file__}) has no '{request.callable}'")
        kwargs = json.loads(request.kwargs_json or "{}")
        if not isinstance(kwargs, dict):
            raise InterfaceError(
                f"env.python.kwargs must be a JSON object, got {request.kwargs_json!r}")
        self.env = factory(**kwargs)
        self.info_keys = list(request.info_keys)

        observation_space = getattr(self.env, "observation_space", None)
        action_space = getattr(self.env, "action_space", None)
        if not hasattr(observation_space, "shape"):
            raise InterfaceError(
                f"observation_space must have a shape, got {observation_space!r}")
        if not (hasattr(action_space, "low") and hasattr(action_space, "high")):
            raise InterfaceError(
                f"action_space must be a Box with low and high, got {action_space!r}")
        self.observation_shape = [int(n) for n in observation_space.shape]
        self.action_space = action_space
        self.action_shape = tuple(int(n) for n in getattr(action_space, "shape", ()) or ())
        self.evaluation_episodes = int(getattr(self.env, "evaluation_episodes", 0) or 0)
        has_reset_evaluation = callable(getattr(self.env, "reset_evaluation", None))
        if self.evaluation_episodes > 0 and not has_reset_evaluation:
            raise InterfaceError(
                "evaluation_episodes is set but there is no reset_evaluation(index)")

    def spaces(self, bridge_pb2):
        spaces = bridge_pb2.Spaces()
        spaces.observation_shape.extend(self.observation_shape)
        spaces.action_low.extend(flatten(self.action_space.low, "action_space.low"))
        spaces.action_high.extend(flatten(self.action_space.high, "action_space.high"))
        spaces.max_episode_steps = step_limit(self.env)
        spaces.evaluation_episodes = self.evaluation_episodes
        kind = type(self.env)
        python = sys.version.split()[0]
        spaces.description = f"{kind.__module__}.{kind.__qualname__} (Python {python})"
        return spaces

    def reset(self, request, bridge_pb2):
        if request.HasField("evaluation_index") and self.evaluation_episodes > 0:
            result = self.env.reset_evaluation(request.evaluation_index)
        else:
            result = self.env.reset(seed=request.seed)
        if not (isinstance(result, tuple) and len(result) == 2):
            raise InterfaceError(
                f"reset must return (observation, info), got {type(result).__name__}")
        observation = bridge_pb2.Observation()
        observation.observation.extend(flatten(result[0], "the observation"))
        return observation

    def action(self, values):
        numpy = sys.modules.get("numpy")
        if numpy is None or not self.action_shape:
            return list(values)
        dtype = getattr(self.action_space, "dtype", None) or numpy.float32
        return numpy.asarray(values, dtype=dtype).reshape(self.action_shape)

    def step(self, request, bridge_pb2):
        result = self.env.step(self.action(request.action))
        if not (isinstance(result, tuple) and len(result) == 5):
            size = len(result) if isinstance(result, tuple) else type(result).__name__
            raise InterfaceError(
                f"step must return (observation, reward, terminated, truncated, info), got {size}"
                " values (a Gymnasium < 0.26 environment needs a wrapper)")
        observation, reward, terminated, truncated, info = result
        if not isinstance(info, dict):
            raise InterfaceError(f"step's info must be a dict, got {type(info).__name__}")
        transition = bridge_pb2.Transition()
        transition.observation.extend(flatten(observation, "the observation"))
        transition.reward = float(reward)
        transition.terminated = bool(terminated)
        transition.truncated = bool(truncated)
        for key in self.info_keys:
            if key in info:
                values = flatten(info[key], f"info['{key}']")
                if len(values) != 1:
                    raise InterfaceError(f"info['{key}'] must be one number, got {len(values)}")
                transition.info[key] = values[0]
        return transition

    def close(self):
        close = getattr(self.env, "close", None)
        if callable(close):
            close()


def error_response(bridge_pb2, stage, error):
    response = bridge_pb2.Response()
    response.error.stage = stage
    response.error.message = f"{type(error).__name__}: {error}"
    if not isinstance(error, InterfaceError):
        # From the first frame outside this file: the object's own code.
        frames = error.__traceback__
        while frames is not None and frames.tb_frame.f_code.co_filename == __file__:
            frames = frames.tb_next
        response.error.traceback = "".join(traceback.format_exception(type(error), error, frames))
    return response


def serve(sock, bridge_pb2):
    request = read_request(sock, bridge_pb2)
    if request is None:
        return 0
    if request.WhichOneof("kind") != "open":
        raise EOFError(f"the first request must be open, got {request.WhichOneof('kind')}")
    stage = "open"
    try:
        served = Served(request.open)
        response = bridge_pb2.Response(spaces=served.spaces(bridge_pb2))
        write_response(sock, response)
        while True:
            request = read_request(sock, bridge_pb2)
            if request is None:
                served.close()
                return 0
            stage = request.WhichOneof("kind")
            if stage == "reset":
                response = bridge_pb2.Response(observation=served.reset(request.reset, bridge_pb2))
            elif stage == "step":
                response = bridge_pb2.Response(transition=served.step(request.step, bridge_pb2))
            elif stage == "close":
                served.close()
                write_response(sock, bridge_pb2.Response(closed=bridge_pb2.Closed()))
                return 0
            else:
                raise InterfaceError(f"unexpected request {stage}")
            write_response(sock, response)
    except Exception as error:  # the object's own exceptions, reported to the actor
        write_response(sock, error_response(bridge_pb2, stage, error))
        return 1


def main(argv):
    # Parsed by hand: argparse costs a noticeable share of the start-up, and the evaluator
    # starts one of these per evaluation episode.
    usage = "usage: bridge_server.py --fd N --proto-dir DIR"
    options = dict(zip(argv[1::2], argv[2::2]))
    if len(argv) != 5 or set(options) != {"--fd", "--proto-dir"}:
        print(usage, file=sys.stderr)
        return 2
    sys.path.insert(0, options["--proto-dir"])
    try:
        from unthrottle import bridge_pb2
    except ImportError as error:
        print(f"bridge_server.py: {sys.executable} cannot import the bridge's messages ({error});"
              " it needs protobuf (Debian: python3-protobuf; pip: protobuf)", file=sys.stderr)
        return 3

    with socket.socket(fileno=int(options["--fd"])) as sock:
        return serve(sock, bridge_pb2)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
