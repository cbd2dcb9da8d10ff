"""Robot backends: the interface, the simulated Brian (default) and the external JSON adapter."""

from woz_console.robot.base import RobotBackend as RobotBackend
from woz_console.robot.base import RobotReport as RobotReport
from woz_console.robot.base import RobotState as RobotState
from woz_console.robot.brian_model import BodyDimensions as BodyDimensions
from woz_console.robot.brian_model import BrianPose as BrianPose
from woz_console.robot.brian_model import FaceShape as FaceShape
from woz_console.robot.brian_model import Segment as Segment
from woz_console.robot.external import ExternalConfig as ExternalConfig
from woz_console.robot.external import ExternalRobot as ExternalRobot
from woz_console.robot.simulated import SimulatedBrian as SimulatedBrian
from woz_console.robot.simulated import SimulationConfig as SimulationConfig
from woz_console.robot.speech import EspeakSpeaker as EspeakSpeaker
from woz_console.robot.speech import Speaker as Speaker
from woz_console.robot.speech import SpeechConfig as SpeechConfig
from woz_console.robot.speech import make_speaker as make_speaker

__all__ = ["BodyDimensions", "BrianPose", "EspeakSpeaker", "ExternalConfig", "ExternalRobot", "FaceShape", "RobotBackend", "RobotReport",
           "RobotState", "Segment", "SimulatedBrian", "SimulationConfig", "Speaker", "SpeechConfig",
           "make_speaker"]
