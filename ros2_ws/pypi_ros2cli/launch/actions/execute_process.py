"""ExecuteProcess: run a command as a child process of the launch."""
import dataclasses
import os
import shlex
from typing import Callable, List, Optional

from ..action import Action
from ..utilities import normalize_to_list_of_substitutions, perform_substitutions

OUTPUT_MODES = ('screen', 'log', 'both', 'own_log')


@dataclasses.dataclass
class ProcessSpec:
    """Everything the launch service needs to run, stop and respawn one process."""
    name: str
    cmd: List[str]
    cwd: Optional[str]
    env: dict
    shell: bool
    output: str
    emulate_tty: bool
    sigterm_timeout: float
    sigkill_timeout: float
    respawn: bool
    respawn_delay: Optional[float]
    on_exit: Optional[Callable[[int], list]]


def _subs_or_none(value):
    return None if value is None else normalize_to_list_of_substitutions(value)


class ExecuteProcess(Action):

    def __init__(self, *, cmd, name=None, cwd=None, env=None, additional_env=None,
                 shell=False, output='log', emulate_tty=False, sigterm_timeout=5,
                 sigkill_timeout=5, respawn=False, respawn_delay=None, prefix=None,
                 on_exit=None, log_cmd=False, cached_output=False, **kwargs):
        # cached_output is accepted for compatibility: output is always handled line by line.
        super().__init__(**kwargs)
        self.__cmd = [normalize_to_list_of_substitutions(part) for part in cmd]
        self.__name = _subs_or_none(name)
        self.__cwd = _subs_or_none(cwd)
        self.__env = None if env is None else {
            tuple(normalize_to_list_of_substitutions(k)): normalize_to_list_of_substitutions(v)
            for k, v in env.items()}
        self.__additional_env = {
            tuple(normalize_to_list_of_substitutions(k)): normalize_to_list_of_substitutions(v)
            for k, v in (additional_env or {}).items()}
        self.__shell = shell
        self.__output = normalize_to_list_of_substitutions(output)
        self.__emulate_tty = emulate_tty
        self.__sigterm_timeout = sigterm_timeout
        self.__sigkill_timeout = sigkill_timeout
        self.__respawn = respawn
        self.__respawn_delay = respawn_delay
        self.__prefix = _subs_or_none(prefix)
        self.__on_exit = on_exit
        self.__log_cmd = log_cmd
        self._process = None

    @property
    def cmd(self):
        return self.__cmd

    @property
    def process_details(self):
        return None if self._process is None else {
            'name': self._process.label, 'cmd': self._process.spec.cmd,
            'pid': self._process.child.pid if self._process.child else None}

    def _perform_cmd(self, context):
        """The command line as strings; launch_ros.actions.Node extends this."""
        return [perform_substitutions(context, part) for part in self.__cmd]

    def _default_name(self, cmd):
        return os.path.basename(cmd[0]) if cmd else 'process'

    def _timeout(self, context, value, key):
        # ROS 2 lets `sigterm_timeout:=N` on the command line override every process.
        if key in context.launch_configurations:
            return float(context.launch_configurations[key])
        if isinstance(value, (int, float)):
            return value
        return float(perform_substitutions(context, value))

    def _environment(self, context):
        if self.__env is not None:
            env = {perform_substitutions(context, list(k)): perform_substitutions(context, v)
                   for k, v in self.__env.items()}
        else:
            env = dict(context.environment)
        for k, v in self.__additional_env.items():
            env[perform_substitutions(context, list(k))] = perform_substitutions(context, v)
        # Python children would otherwise buffer stdout in the pipe and print late.
        env.setdefault('PYTHONUNBUFFERED', '1')
        return env

    def _on_exit_entities(self, returncode):
        handler = self.__on_exit
        if handler is None:
            return []
        if callable(handler) and not isinstance(handler, Action):
            result = handler(returncode)
        else:
            result = handler
        if result is None:
            return []
        return list(result) if isinstance(result, (list, tuple)) else [result]

    def execute(self, context):
        cmd = self._perform_cmd(context)
        name = (perform_substitutions(context, self.__name) if self.__name is not None
                else self._default_name(cmd))
        # A per-process prefix wins over `ros2 launch --launch-prefix`.
        prefix = (perform_substitutions(context, self.__prefix) if self.__prefix is not None
                  else context.launch_configurations.get('launch-prefix'))
        if prefix:
            cmd = shlex.split(prefix) + cmd
        # `ros2 launch -a` shows every process's output whatever the launch file says.
        output = os.environ.get('OVERRIDE_LAUNCH_PROCESS_OUTPUT') or \
            perform_substitutions(context, self.__output)
        if output not in OUTPUT_MODES:
            raise ValueError(f"output '{output}' is not one of {list(OUTPUT_MODES)}")
        respawn = self.__respawn
        if not isinstance(respawn, bool):
            respawn = perform_substitutions(
                context, normalize_to_list_of_substitutions(respawn)).lower() in ('true', '1')
        spec = ProcessSpec(
            name=name, cmd=cmd,
            cwd=None if self.__cwd is None else perform_substitutions(context, self.__cwd),
            env=self._environment(context), shell=self.__shell, output=output,
            emulate_tty=bool(self.__emulate_tty),
            sigterm_timeout=self._timeout(context, self.__sigterm_timeout, 'sigterm_timeout'),
            sigkill_timeout=self._timeout(context, self.__sigkill_timeout, 'sigkill_timeout'),
            respawn=respawn, respawn_delay=self.__respawn_delay,
            on_exit=self._on_exit_entities)
        if self.__log_cmd:
            from .. import logging as launch_logging
            launch_logging.get_logger(name).info(
                "process details: cmd='{}', cwd='{}', custom_env?={}".format(
                    ' '.join(cmd), spec.cwd, self.__env is not None))
        self._process = context.launch_service.start_process(spec)
        return None
