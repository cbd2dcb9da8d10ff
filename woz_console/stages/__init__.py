"""Stage scripts as data (schema, loader) and the runner that plays them on a robot (no GUI)."""

from woz_console.stages.loader import StageScriptError as StageScriptError
from woz_console.stages.loader import default_stage_dir as default_stage_dir
from woz_console.stages.loader import load_stage as load_stage
from woz_console.stages.loader import load_stages as load_stages
from woz_console.stages.runner import SAY_BEHAVIOUR_ID as SAY_BEHAVIOUR_ID
from woz_console.stages.runner import RunnerConfig as RunnerConfig
from woz_console.stages.runner import StageRunner as StageRunner
from woz_console.stages.schema import EXPRESSIONS as EXPRESSIONS
from woz_console.stages.schema import GESTURES as GESTURES
from woz_console.stages.schema import Behaviour as Behaviour
from woz_console.stages.schema import Loop as Loop
from woz_console.stages.schema import Stage as Stage
from woz_console.stages.schema import Timer as Timer
from woz_console.stages.state import LoopState as LoopState
from woz_console.stages.state import QueueItem as QueueItem
from woz_console.stages.state import RunnerState as RunnerState
from woz_console.stages.state import TimerState as TimerState
from woz_console.stages.state import TriggerResult as TriggerResult

__all__ = ["Behaviour", "EXPRESSIONS", "GESTURES", "Loop", "LoopState", "QueueItem", "RunnerConfig",
           "RunnerState", "SAY_BEHAVIOUR_ID", "Stage", "StageRunner", "StageScriptError", "Timer",
           "TimerState", "TriggerResult", "default_stage_dir", "load_stage", "load_stages"]
