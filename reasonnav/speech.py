"""Speech output and input behind small interfaces shared by the simulator and the ROS robot.

* :class:`SpeechOut` (``say``, ``speaking``) is implemented by :class:`Pyttsx3Speech`: real speech
  synthesis with pyttsx3's espeak-ng driver in a background thread, optionally played through
  ``aplay``/``paplay`` when one is installed.
* :class:`SpeechIn` (``transcribe``) is implemented by :class:`VoskRecognizer`: offline recognition
  with a Vosk model directory given as an argument or by the ``REASONNAV_VOSK_MODEL`` environment
  variable.
* :class:`AudioDialogue` is the ``--speech audio`` mode of the simulator: a person's answer text is
  synthesized, resampled to 16 kHz mono and recognized, so the robot hears what a microphone would
  give it, recognition errors included.
* :class:`LocalSpeech` (:func:`create_local_speech`) is the ROS robot's ``speech_mode=local``: the
  Robot protocol's ``say`` / ``speaking`` / ``listen`` / ``heard`` through the robot's own
  loudspeaker (``aplay``) and microphone (``arecord``), recognized by Vosk as the audio arrives.

System packages: ``apt-get install espeak-ng libespeak-ng1`` for synthesis, ``alsa-utils`` for
``aplay`` / ``arecord`` on a robot. Vosk models are not on PyPI: download one from
https://alphacephei.com/vosk/models (e.g. ``vosk-model-small-en-us-0.15``), unpack it and point
``REASONNAV_VOSK_MODEL`` at the folder.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import json
import math
import os
import queue
import shutil
import subprocess
import tempfile
import threading
import time
import wave
from collections.abc import Sequence
from dataclasses import dataclass
from math import gcd
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

VOSK_MODEL_ENV = "REASONNAV_VOSK_MODEL"
"""Environment variable naming the Vosk model directory."""
VOSK_SAMPLE_RATE = 16000
"""Hz: the rate Vosk's small English models are trained on."""
ESPEAK_LIBRARIES = ("libespeak-ng.so.1", "libespeak-ng.so", "espeak-ng", "libespeak.so.1")
"""Shared-library names the pyttsx3 espeak driver can use."""
DEFAULT_RATE = 175
"""Words per minute for synthesis."""
MIC_DEVICE_ENV = "REASONNAV_MIC_DEVICE"
"""Environment variable naming the ALSA capture device for :class:`LocalSpeech` (``arecord -D``)."""

_INSTALL_ESPEAK = "install it with `apt-get install espeak-ng libespeak-ng1` (Debian/Ubuntu)"
_INSTALL_ALSA = "install it with `apt-get install alsa-utils` (Debian/Ubuntu)"
_GET_VOSK = (
    "Download a model from https://alphacephei.com/vosk/models (for English, e.g. vosk-model-small-en-us-0.15), "
    f"unzip it, and point the {VOSK_MODEL_ENV} environment variable (or the model_dir argument / "
    "the speech.vosk_model config entry) at the unpacked folder."
)


class SpeechUnavailable(RuntimeError):
    """Speech synthesis or recognition cannot run here (a system package or a model is missing)."""


class SpeechError(ValueError):
    """Bad input to speech I/O (empty text, unreadable audio)."""


@runtime_checkable
class SpeechOut(Protocol):
    """Something that speaks."""

    def say(self, text: str) -> None:
        """Start saying ``text``; returns at once."""
        ...

    def speaking(self) -> bool:
        """Whether an utterance is still being produced."""
        ...


@runtime_checkable
class SpeechIn(Protocol):
    """Something that turns audio into text."""

    def transcribe(self, audio: str | Path | bytes, sample_rate: int = VOSK_SAMPLE_RATE) -> str:
        """Recognize speech in a WAV file or in 16-bit mono PCM bytes at ``sample_rate`` Hz."""
        ...


# ---------------------------------------------------------------------------------------------- audio files


def read_wav(path: str | Path) -> tuple[np.ndarray, int]:
    """Read a PCM WAV file as mono float samples.

    Args:
        path: the file.

    Returns:
        (samples in [-1, 1] as float32, sample rate in Hz); channels are averaged.

    Raises:
        FileNotFoundError: no such file.
        SpeechError: not a PCM WAV file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no audio file {str(path)!r}")
    try:
        with wave.open(str(path), "rb") as w:
            n_ch, width, rate, n = w.getnchannels(), w.getsampwidth(), w.getframerate(), w.getnframes()
            raw = w.readframes(n)
    except (wave.Error, EOFError) as exc:
        raise SpeechError(f"{str(path)!r} is not a readable PCM WAV file: {exc}") from exc
    if width == 1:
        x = (np.frombuffer(raw, dtype=np.uint8).astype(np.float32) - 128.0) / 128.0
    elif width == 2:
        x = np.frombuffer(raw, dtype="<i2").astype(np.float32) / 32768.0
    elif width == 4:
        x = np.frombuffer(raw, dtype="<i4").astype(np.float32) / 2147483648.0
    else:
        raise SpeechError(f"{str(path)!r}: unsupported sample width of {width} bytes")
    if n_ch > 1:
        x = x[: len(x) // n_ch * n_ch].reshape(-1, n_ch).mean(axis=1)
    return x.astype(np.float32), int(rate)


def write_wav(path: str | Path, samples: np.ndarray, sample_rate: int) -> Path:
    """Write mono float samples in [-1, 1] as a 16-bit PCM WAV file; returns the path."""
    path = Path(path)
    pcm = np.clip(np.asarray(samples, dtype=np.float64), -1.0, 1.0)
    data = (pcm * 32767.0).round().astype("<i2").tobytes()
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(int(sample_rate))
        w.writeframes(data)
    return path


def resample(samples: np.ndarray, rate_in: int, rate_out: int) -> np.ndarray:
    """Resample mono audio with a polyphase anti-aliasing filter (scipy.signal.resample_poly)."""
    if rate_in <= 0 or rate_out <= 0:
        raise SpeechError(f"sample rates must be positive, got {rate_in} -> {rate_out}")
    if rate_in == rate_out:
        return np.asarray(samples, dtype=np.float32)
    from scipy.signal import resample_poly

    g = gcd(int(rate_in), int(rate_out))
    return resample_poly(np.asarray(samples, dtype=np.float64), rate_out // g, rate_in // g).astype(np.float32)


def wav_duration(path: str | Path) -> float:
    """Length of a WAV file in seconds."""
    with wave.open(str(path), "rb") as w:
        return w.getnframes() / float(w.getframerate())


def to_pcm16(samples: np.ndarray) -> bytes:
    """Float samples in [-1, 1] to little-endian 16-bit PCM bytes."""
    return (np.clip(np.asarray(samples, dtype=np.float64), -1.0, 1.0) * 32767.0).round().astype("<i2").tobytes()


# ---------------------------------------------------------------------------------------------- synthesis


def check_espeak(libraries: Sequence[str] = ESPEAK_LIBRARIES) -> str:
    """Find the espeak-ng shared library that pyttsx3's espeak driver loads.

    Args:
        libraries: library names to try.

    Returns:
        The name that loaded.

    Raises:
        SpeechUnavailable: none of them loads.
    """
    for name in libraries:
        candidates = [name]
        found = ctypes.util.find_library(name.removeprefix("lib").split(".so")[0])
        if found:
            candidates.append(found)
        for cand in candidates:
            try:
                ctypes.CDLL(cand)
                return cand
            except OSError:
                continue
    raise SpeechUnavailable(f"speech synthesis needs the espeak-ng library, which is not installed: {_INSTALL_ESPEAK}")


@dataclass
class _Job:
    text: str
    path: Path
    rate: int
    voice: str | None
    volume: float
    done: threading.Event
    error: BaseException | None = None


class _TtsWorker:
    """The one thread that owns the pyttsx3 engine (espeak can be initialised once per process)."""

    _instance: _TtsWorker | None = None
    _lock = threading.Lock()

    def __init__(self) -> None:
        self._jobs: queue.Queue[_Job] = queue.Queue()
        self._ready = threading.Event()
        self._init_error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="reasonnav-tts", daemon=True)
        self._thread.start()
        self._ready.wait(timeout=30.0)
        if not self._ready.is_set():
            raise SpeechUnavailable("the pyttsx3 engine did not start within 30 s")
        if self._init_error is not None:
            raise SpeechUnavailable(f"could not start pyttsx3 with espeak-ng: {self._init_error}") from self._init_error

    @classmethod
    def get(cls) -> _TtsWorker:
        with cls._lock:
            if cls._instance is None or not cls._instance._thread.is_alive():
                cls._instance = _TtsWorker()
            return cls._instance

    def _run(self) -> None:
        try:
            import pyttsx3

            engine = pyttsx3.init("espeak")
            # pyttsx3 starts "busy": commands queued before the first loop (including the loop's own
            # end marker) all run at once and the first runAndWait returns before synthesis ends.
            # One empty loop first puts the engine in its steady, idle state.
            engine.runAndWait()
            from pyttsx3.drivers import _espeak
            from pyttsx3.drivers import espeak as espeak_driver

            # The driver prints "Audio saved to ..." for every file. Silence its module's print only:
            # redirecting sys.stdout would swallow every other thread's output while synthesizing.
            espeak_driver.print = lambda *args, **kwargs: None  # type: ignore[attr-defined]
            sync = _espeak.Synchronize
            sync()
        except BaseException as exc:  # noqa: BLE001 - reported to the caller as SpeechUnavailable
            self._init_error = exc
            self._ready.set()
            return
        self._ready.set()
        while True:
            job = self._jobs.get()
            try:
                engine.setProperty("rate", job.rate)
                engine.setProperty("volume", job.volume)
                if job.voice is not None:
                    engine.setProperty("voice", job.voice)
                # espeak-ng queues parameter changes on its own thread, and pyttsx3's runAndWait
                # cancels whatever is still queued there: let them land first.
                sync()
                engine.save_to_file(job.text, str(job.path))
                engine.runAndWait()
                sync()  # espeak-ng is idle again before the next job
                if not job.path.is_file():
                    raise SpeechUnavailable(f"pyttsx3 wrote no audio file for {job.text!r}")
            except BaseException as exc:  # noqa: BLE001 - handed back to the waiting caller
                job.error = exc
            finally:
                job.done.set()

    def synthesize(self, job: _Job, timeout: float = 60.0) -> None:
        self._jobs.put(job)
        if not job.done.wait(timeout):
            raise SpeechUnavailable(f"speech synthesis of {job.text[:40]!r} did not finish within {timeout} s")
        if job.error is not None:
            if isinstance(job.error, SpeechUnavailable | SpeechError):
                raise job.error
            raise SpeechUnavailable(f"speech synthesis failed: {job.error}") from job.error


def _find_player() -> list[str] | None:
    for exe, args in (("aplay", ["-q"]), ("paplay", []), ("play", ["-q"])):
        path = shutil.which(exe)
        if path:
            return [path, *args]
    return None


@dataclass
class Utterance:
    """One thing said.

    Attributes:
        text: the words.
        wav: the synthesized audio file.
        duration: seconds of audio.
        played: whether it went to a loudspeaker.
    """

    text: str
    wav: Path
    duration: float
    played: bool


class Pyttsx3Speech:
    """Real speech synthesis with pyttsx3 (espeak-ng driver), spoken from a background thread.

    ``say`` returns at once; ``speaking`` is True until the utterance has been synthesized and (when
    playback is on) played. Every utterance is kept in :attr:`utterances` with its WAV file and its
    duration, which the simulator uses to charge speaking time on its own clock.

    Args:
        rate: words per minute.
        voice: espeak voice id (e.g. "gmw/en-us"); the default voice when None.
        volume: 0..1.
        play: play through ``aplay``/``paplay``/``play``; None plays when one of them is installed.
        workdir: folder for the WAV files; a private temporary folder when None.

    Raises:
        SpeechUnavailable: espeak-ng is not installed or pyttsx3 cannot start.
    """

    def __init__(
        self,
        rate: int = DEFAULT_RATE,
        voice: str | None = None,
        volume: float = 1.0,
        play: bool | None = None,
        workdir: str | Path | None = None,
    ) -> None:
        if not 40 <= int(rate) <= 600:
            raise SpeechError(f"speech rate must be 40..600 words per minute, got {rate}")
        if not 0.0 <= float(volume) <= 1.0:
            raise SpeechError(f"volume must be in [0, 1], got {volume}")
        check_espeak()
        self.rate = int(rate)
        self.voice = voice
        self.volume = float(volume)
        self._player = _find_player() if play is not False else None
        if play is True and self._player is None:
            raise SpeechUnavailable("playback asked for, but none of aplay, paplay or play is installed")
        if workdir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="reasonnav-speech-")
            self.workdir = Path(self._tmp.name)
        else:
            self._tmp = None
            self.workdir = Path(workdir)
            self.workdir.mkdir(parents=True, exist_ok=True)
        self._worker = _TtsWorker.get()
        self.utterances: list[Utterance] = []
        self.errors: list[str] = []
        self._pending: queue.Queue[str | None] = queue.Queue()
        self._busy = 0
        self._busy_lock = threading.Lock()
        self._count = 0
        self._speaker = threading.Thread(target=self._speak_loop, name="reasonnav-say", daemon=True)
        self._speaker.start()

    def synthesize_to_file(self, text: str, path: str | Path) -> Path:
        """Synthesize ``text`` into a mono 16-bit WAV file (22050 Hz, espeak-ng's rate); blocks.

        Args:
            text: words to say.
            path: output file.

        Returns:
            The path written.

        Raises:
            SpeechError: empty text.
            SpeechUnavailable: synthesis failed.
        """
        if not isinstance(text, str) or not text.strip():
            raise SpeechError(f"nothing to say: text must be a non-empty string, got {text!r}")
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        job = _Job(text, path, self.rate, self.voice, self.volume, threading.Event())
        self._worker.synthesize(job)
        return path

    def say(self, text: str) -> None:
        """Start saying ``text`` (synthesized, then played if playback is on); returns at once."""
        if not isinstance(text, str) or not text.strip():
            raise SpeechError(f"nothing to say: text must be a non-empty string, got {text!r}")
        with self._busy_lock:
            self._busy += 1
        self._pending.put(text)

    def speaking(self) -> bool:
        """Whether an utterance is still being synthesized or played."""
        with self._busy_lock:
            return self._busy > 0

    @property
    def last_duration(self) -> float:
        """Seconds of audio of the last finished utterance (0 before any)."""
        return self.utterances[-1].duration if self.utterances else 0.0

    def close(self) -> None:
        """Stop the speaking thread after what is queued, and remove a private temporary folder."""
        self._pending.put(None)
        self._speaker.join(timeout=30.0)
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> Pyttsx3Speech:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _speak_loop(self) -> None:
        while True:
            text = self._pending.get()
            if text is None:
                return
            try:
                self._count += 1
                wav = self.synthesize_to_file(text, self.workdir / f"say_{self._count:04d}.wav")
                played = False
                if self._player is not None:
                    try:
                        r = subprocess.run([*self._player, str(wav)], capture_output=True, timeout=120, check=False)
                        played = r.returncode == 0
                        if not played:
                            self.errors.append(f"playback failed: {r.stderr.decode(errors='replace').strip()}")
                    except (OSError, subprocess.TimeoutExpired) as exc:
                        self.errors.append(f"playback failed: {exc}")
                self.utterances.append(Utterance(text, wav, wav_duration(wav), played))
            except (SpeechUnavailable, SpeechError, OSError) as exc:
                self.errors.append(str(exc))
            finally:
                with self._busy_lock:
                    self._busy -= 1


# ---------------------------------------------------------------------------------------------- recognition


def find_vosk_model(model_dir: str | Path | None = None) -> Path:
    """The Vosk model directory from the argument or ``REASONNAV_VOSK_MODEL``.

    Raises:
        SpeechUnavailable: none given, or the folder is not an unpacked Vosk model.
    """
    source = "the model_dir argument"
    if model_dir is None or str(model_dir) == "":
        env = os.environ.get(VOSK_MODEL_ENV, "")
        if not env:
            raise SpeechUnavailable(f"no Vosk speech-recognition model is set ({VOSK_MODEL_ENV} is empty). {_GET_VOSK}")
        model_dir, source = env, f"{VOSK_MODEL_ENV}"
    path = Path(model_dir).expanduser()
    if not path.is_dir():
        raise SpeechUnavailable(f"the Vosk model folder {str(path)!r} (from {source}) does not exist. {_GET_VOSK}")
    has_am = (path / "am" / "final.mdl").is_file() or (path / "final.mdl").is_file()
    has_conf = (path / "conf" / "mfcc.conf").is_file() or (path / "mfcc.conf").is_file()
    if not (has_am and has_conf):
        raise SpeechUnavailable(
            f"{str(path)!r} (from {source}) is not a Vosk model folder: it has no am/final.mdl and conf/mfcc.conf. "
            + _GET_VOSK
        )
    return path


class VoskRecognizer:
    """Offline speech recognition with a Vosk (Kaldi) model.

    Args:
        model_dir: the unpacked model folder; ``REASONNAV_VOSK_MODEL`` when None.
        sample_rate: Hz the recognizer is fed at (audio is resampled to it).

    Raises:
        SpeechUnavailable: no model folder, not a model folder, or Vosk cannot load it.
    """

    def __init__(self, model_dir: str | Path | None = None, sample_rate: int = VOSK_SAMPLE_RATE) -> None:
        self.model_dir = find_vosk_model(model_dir)
        self.sample_rate = int(sample_rate)
        try:
            import vosk
        except ImportError as exc:  # pragma: no cover - vosk is a dependency
            raise SpeechUnavailable(f"the vosk package is not installed: pip install vosk ({exc})") from exc
        vosk.SetLogLevel(-1)
        self._vosk = vosk
        try:
            self._model = vosk.Model(str(self.model_dir))
        except Exception as exc:
            raise SpeechUnavailable(
                f"Vosk could not load the model in {str(self.model_dir)!r}: {exc}. {_GET_VOSK}"
            ) from exc

    def transcribe(self, audio: str | Path | bytes | np.ndarray, sample_rate: int | None = None) -> str:
        """Recognize speech.

        Args:
            audio: a WAV file path, 16-bit little-endian mono PCM bytes, or float samples in [-1, 1].
            sample_rate: Hz of ``audio`` when it is bytes or samples (default: the recognizer's rate);
                ignored for WAV files, whose header says.

        Returns:
            The recognized words, lower case ("" for silence).

        Raises:
            SpeechError: unreadable audio.
        """
        if isinstance(audio, str | Path):
            x, rate = read_wav(audio)
        elif isinstance(audio, bytes | bytearray | memoryview):
            b = bytes(audio)
            if len(b) % 2:
                raise SpeechError("PCM bytes must be 16-bit samples (an even number of bytes)")
            x = np.frombuffer(b, dtype="<i2").astype(np.float32) / 32768.0
            rate = int(sample_rate or self.sample_rate)
        elif isinstance(audio, np.ndarray):
            x = audio.astype(np.float32).reshape(-1)
            rate = int(sample_rate or self.sample_rate)
        else:
            raise SpeechError(f"audio must be a WAV path, PCM bytes or a sample array, got {type(audio).__name__}")
        pcm = to_pcm16(resample(x, rate, self.sample_rate))
        stream = self.stream()
        chunk = 8000  # bytes: 0.25 s at 16 kHz
        for i in range(0, len(pcm), chunk):
            stream.accept(pcm[i : i + chunk])
        return stream.finish()

    def stream(self) -> VoskStream:
        """A fresh incremental recognizer fed 16-bit mono PCM at :attr:`sample_rate` Hz."""
        return VoskStream(self._vosk.KaldiRecognizer(self._model, float(self.sample_rate)))


class VoskStream:
    """Incremental recognition: feed PCM as it is captured, read the words so far.

    Args:
        recognizer: a ``vosk.KaldiRecognizer``.
    """

    def __init__(self, recognizer: object) -> None:
        self._rec = recognizer
        self.segments: list[str] = []

    def accept(self, pcm: bytes) -> None:
        """Feed 16-bit little-endian mono PCM bytes; a finished utterance segment is kept in :attr:`segments`."""
        if self._rec.AcceptWaveform(bytes(pcm)):  # type: ignore[attr-defined]
            self._keep(self._rec.Result(), "text")  # type: ignore[attr-defined]

    def partial(self) -> str:
        """The words of the segment still being spoken ("" between segments)."""
        return str(json.loads(self._rec.PartialResult()).get("partial", "")).strip()  # type: ignore[attr-defined]

    @property
    def text(self) -> str:
        """The finished segments' words."""
        return " ".join(self.segments)

    def finish(self) -> str:
        """Flush the last segment and return all the words, lower case ("" for silence)."""
        self._keep(self._rec.FinalResult(), "text")  # type: ignore[attr-defined]
        return self.text

    def _keep(self, result_json: str, key: str) -> None:
        words = str(json.loads(result_json).get(key, "")).strip()
        if words:
            self.segments.append(words)


# ---------------------------------------------------------------------------------------------- dialogue


def synthesize_resampled(tts: Pyttsx3Speech, text: str, path: str | Path, sample_rate: int = VOSK_SAMPLE_RATE) -> Path:
    """Synthesize ``text`` and write it resampled to ``sample_rate`` Hz, mono, 16-bit PCM.

    Args:
        tts: the synthesizer.
        text: words.
        path: output WAV file (the synthesizer's own file goes beside it, suffixed ``_tts``).
        sample_rate: Hz.

    Returns:
        ``path``.
    """
    path = Path(path)
    raw = tts.synthesize_to_file(text, path.with_name(path.stem + "_tts.wav"))
    x, rate = read_wav(raw)
    return write_wav(path, resample(x, rate, sample_rate), sample_rate)


@dataclass
class Exchange:
    """One question and answer spoken and heard.

    Attributes:
        question: what the robot said.
        answer: what the person said (the text given to the synthesizer).
        heard: what the recognizer made of the answer.
        question_wav: the question's audio (None when it was not synthesized).
        answer_wav: the answer's audio resampled to 16 kHz mono (None for no answer).
        question_duration: seconds.
        answer_duration: seconds.
    """

    question: str
    answer: str
    heard: str
    question_wav: Path | None
    answer_wav: Path | None
    question_duration: float
    answer_duration: float


class AudioDialogue:
    """The ``--speech audio`` mode: speak the question and the answer, and recognize the answer.

    Args:
        tts: the synthesizer; a :class:`Pyttsx3Speech` without playback when None.
        stt: the recognizer; a :class:`VoskRecognizer` (model from ``REASONNAV_VOSK_MODEL``) when None.
        workdir: folder for the audio files; the synthesizer's when None.
        sample_rate: Hz the recognizer is fed at.

    Raises:
        SpeechUnavailable: espeak-ng or the Vosk model is missing (raised here, at start-up).
    """

    def __init__(
        self,
        tts: Pyttsx3Speech | None = None,
        stt: SpeechIn | None = None,
        workdir: str | Path | None = None,
        sample_rate: int = VOSK_SAMPLE_RATE,
    ) -> None:
        self.stt = stt if stt is not None else VoskRecognizer(sample_rate=sample_rate)
        self.tts = tts if tts is not None else Pyttsx3Speech(play=False)
        self.workdir = Path(workdir) if workdir is not None else self.tts.workdir
        self.workdir.mkdir(parents=True, exist_ok=True)
        self.sample_rate = int(sample_rate)
        self.exchanges: list[Exchange] = []
        self._n = 0

    def prepare(self, text: str, name: str) -> Path:
        """Synthesize ``text`` as the recognizer's input (see :func:`synthesize_resampled`)."""
        return synthesize_resampled(self.tts, text, self.workdir / f"{name}.wav", self.sample_rate)

    def exchange(self, question: str, answer: str) -> str:
        """Say the question, then hear the answer through synthesis and recognition.

        Args:
            question: the robot's words.
            answer: the person's words; "" when they did not answer (nothing is heard).

        Returns:
            The recognized answer text.
        """
        self._n += 1
        q_wav = self.tts.synthesize_to_file(question, self.workdir / f"x{self._n:04d}_question.wav")
        q_dur = wav_duration(q_wav)
        if not answer or not answer.strip():
            self.exchanges.append(Exchange(question, answer, "", q_wav, None, q_dur, 0.0))
            return ""
        a_wav = self.prepare(answer, f"x{self._n:04d}_answer")
        heard = self.stt.transcribe(a_wav, self.sample_rate)
        self.exchanges.append(Exchange(question, answer, heard, q_wav, a_wav, q_dur, wav_duration(a_wav)))
        return heard


# ---------------------------------------------------------------------------------------------- robot speech


@dataclass
class _Capture:
    """One listening window of :class:`LocalSpeech`."""

    n: int
    timeout: float
    done: threading.Event
    cancel: threading.Event
    text: str = ""
    error: BaseException | None = None
    wav: Path | None = None
    proc: subprocess.Popen | None = None


class LocalSpeech:
    """Speech through the robot's own loudspeaker and microphone (the ROS robot's ``speech_mode=local``).

    The Robot protocol's four non-blocking speech calls (:mod:`reasonnav.robot`):

    * ``say`` / ``speaking``: :class:`Pyttsx3Speech`, played through ``aplay`` / ``paplay`` / ``play``.
    * ``listen`` / ``heard``: the microphone is captured by ``arecord`` (alsa-utils) in a subprocess as
      16 kHz mono 16-bit PCM and recognized by Vosk chunk by chunk in a worker thread. The window opens
      when the robot has finished speaking (so it does not hear itself) and closes after ``timeout``
      seconds of audio, or ``end_silence`` seconds of silence after the first words. ``heard()`` is
      None until then, then the words ("" for silence); before any ``listen`` it is "".

    The recognizer is built lazily, at the first ``listen`` (or :meth:`check_input`): a robot without a
    Vosk model can still speak, and a missing model or a missing ``arecord`` raises
    :class:`SpeechUnavailable` from ``listen``, naming everything that is missing.

    Times are seconds of captured audio, i.e. wall time, which is the robot's clock on a real robot.

    Args:
        tts: the synthesizer; ``Pyttsx3Speech(play=play, workdir=workdir)`` when None.
        stt: the recognizer (a :class:`VoskRecognizer`, or any :class:`SpeechIn`, which transcribes the
            whole window at its end); a :class:`VoskRecognizer` on ``model_dir`` at the first listen when None.
        model_dir: the Vosk model folder; ``REASONNAV_VOSK_MODEL`` when None.
        device: ALSA capture device (``arecord -D``, e.g. ``plughw:1,0``); ``REASONNAV_MIC_DEVICE``, else
            the default device, when None.
        play: play what is said on the loudspeaker; True requires a player (the robot must be heard),
            False only synthesizes (tests, a muted robot).
        workdir: folder for the WAV files said and heard; a private temporary folder when None.
        end_silence: seconds of silence after the first words that end the reply.
        recorder: a capture command instead of ``arecord``, writing raw 16-bit little-endian mono PCM at
            ``sample_rate`` Hz to stdout; ``{seconds}`` and ``{rate}`` in it are replaced.
        sample_rate: Hz of the capture (the recognizer's rate).

    Raises:
        SpeechUnavailable: espeak-ng is missing, or ``play`` is True and no player is installed.
        SpeechError: a bad setting.
    """

    def __init__(
        self,
        tts: Pyttsx3Speech | None = None,
        stt: SpeechIn | None = None,
        model_dir: str | Path | None = None,
        device: str | None = None,
        play: bool = True,
        workdir: str | Path | None = None,
        end_silence: float = 1.5,
        recorder: Sequence[str] | None = None,
        sample_rate: int = VOSK_SAMPLE_RATE,
    ) -> None:
        if not (math.isfinite(float(end_silence)) and end_silence > 0):
            raise SpeechError(f"end_silence must be > 0 s, got {end_silence!r}")
        if int(sample_rate) < 8000:
            raise SpeechError(f"sample_rate must be >= 8000 Hz, got {sample_rate!r}")
        if recorder is not None and (isinstance(recorder, str) or not recorder):
            raise SpeechError(f"recorder must be a non-empty command list, got {recorder!r}")
        if tts is None and play and _find_player() is None:
            raise SpeechUnavailable(
                "the robot's speech needs a player for its loudspeaker, and none of aplay, paplay or play is "
                f"installed: {_INSTALL_ALSA} (LocalSpeech(play=False) only synthesizes)"
            )
        self._own_tts = tts is None
        self.tts = tts if tts is not None else Pyttsx3Speech(play=play, workdir=workdir)
        self.workdir = Path(workdir) if workdir is not None else self.tts.workdir
        self.workdir.mkdir(parents=True, exist_ok=True)
        self._stt = stt
        self.model_dir = model_dir
        self.device = device if device is not None else (os.environ.get(MIC_DEVICE_ENV) or None)
        self.end_silence = float(end_silence)
        self.recorder = list(recorder) if recorder is not None else None
        self.sample_rate = int(sample_rate)
        self.heard_log: list[tuple[str, Path | None]] = []
        self._capture: _Capture | None = None
        self._n = 0
        self._lock = threading.Lock()
        self._load_lock = threading.Lock()

    # -- speaking ---------------------------------------------------------------------------
    def say(self, text: str) -> None:
        """Start saying ``text`` on the loudspeaker; returns at once.

        Raises:
            SpeechError: empty text.
        """
        self.tts.say(text)

    def speaking(self) -> bool:
        """Whether an utterance is still being synthesized or played."""
        return self.tts.speaking()

    @property
    def errors(self) -> list[str]:
        """Synthesis and playback errors so far (speaking goes on after one)."""
        return list(self.tts.errors)

    # -- listening --------------------------------------------------------------------------
    def check_input(self) -> None:
        """Make sure listening can work: the capture command exists and the recognizer loads.

        Raises:
            SpeechUnavailable: what is missing (``arecord``, a Vosk model), all of it in one message.
        """
        self._capture_command(1.0)  # raises with every missing part named
        with self._load_lock:
            self._recognizer()

    def listen(self, timeout: float) -> None:
        """Open the microphone for up to ``timeout`` seconds (after the robot stops speaking); returns at once.

        A window still open is closed first (its words are dropped).

        Raises:
            SpeechError: ``timeout`` is not a positive number of seconds.
            SpeechUnavailable: ``arecord`` or the Vosk model folder is missing (a model that is there but
                does not load is reported by :meth:`heard`, since loading takes seconds; :meth:`check_input`
                loads it up front).
        """
        if not (isinstance(timeout, int | float) and math.isfinite(timeout) and timeout > 0):
            raise SpeechError(f"listen timeout must be a number of seconds > 0, got {timeout!r}")
        cmd = self._capture_command(float(timeout))  # cheap checks here; the model loads in the worker
        self._stop_capture()
        self._n += 1
        cap = _Capture(self._n, float(timeout), threading.Event(), threading.Event())
        with self._lock:
            self._capture = cap
        threading.Thread(target=self._capture_loop, args=(cap, cmd), name="reasonnav-listen", daemon=True).start()

    def heard(self) -> str | None:
        """The words heard in the last window; "" for silence (or before any listen); None while listening.

        Raises:
            SpeechUnavailable: the capture failed (e.g. ``arecord`` could not open the device: its message),
                or the Vosk model did not load.
        """
        with self._lock:
            cap = self._capture
        if cap is None:
            return ""
        if not cap.done.is_set():
            return None
        if cap.error is not None:
            if isinstance(cap.error, SpeechUnavailable | SpeechError):
                raise cap.error
            raise SpeechUnavailable(f"listening failed: {type(cap.error).__name__}: {cap.error}") from cap.error
        return cap.text

    def close(self) -> None:
        """Close the microphone and, when this object made it, the synthesizer."""
        self._stop_capture()
        if self._own_tts:
            self.tts.close()

    def __enter__(self) -> LocalSpeech:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- internals --------------------------------------------------------------------------
    def _capture_command(self, timeout: float) -> list[str]:
        """The capture command for a ``timeout``-second window; checks what listening needs.

        Raises:
            SpeechUnavailable: every missing part (capture program, Vosk model) in one message.
        """
        missing: list[str] = []
        seconds = max(1, math.ceil(timeout))
        cmd: list[str] = []
        if self.recorder is not None:
            exe = shutil.which(self.recorder[0]) or (self.recorder[0] if Path(self.recorder[0]).is_file() else None)
            if exe is None:
                missing.append(f"the capture command {self.recorder[0]!r} is not found")
            else:
                cmd = [exe] + [a.replace("{seconds}", str(seconds)).replace("{rate}", str(self.sample_rate))
                               for a in self.recorder[1:]]
        else:
            arecord = shutil.which("arecord")
            if arecord is None:
                missing.append(f"microphone capture needs `arecord`, which is not installed: {_INSTALL_ALSA}")
            else:
                cmd = [arecord, "-q", "-t", "raw", "-f", "S16_LE", "-c", "1", "-r", str(self.sample_rate),
                       "-d", str(seconds)]
                if self.device:
                    cmd += ["-D", self.device]
        if self._stt is None:
            try:
                find_vosk_model(self.model_dir)  # cheap: the folder's files, not the model itself
            except SpeechUnavailable as exc:
                missing.append(str(exc))
        if missing:
            listed = missing[0] if len(missing) == 1 else "; ".join(f"({i}) {m}" for i, m in enumerate(missing, 1))
            raise SpeechUnavailable(f"the robot cannot listen through its microphone (speaking still works): {listed}")
        return cmd

    def _recognizer(self) -> SpeechIn:
        if self._stt is None:
            self._stt = VoskRecognizer(self.model_dir, sample_rate=self.sample_rate)  # loads the model (seconds)
        return self._stt

    def _stop_capture(self) -> None:
        with self._lock:
            cap = self._capture
        if cap is not None and not cap.done.is_set():
            cap.cancel.set()
            if cap.proc is not None:
                _end_process(cap.proc)

    def _capture_loop(self, cap: _Capture, cmd: list[str]) -> None:
        buf = bytearray()
        proc: subprocess.Popen | None = None
        watchdog: threading.Timer | None = None
        try:
            with self._load_lock:
                stt = self._recognizer()
            guard = time.monotonic() + 300.0  # a stuck synthesizer does not keep the microphone shut forever
            while self.tts.speaking() and not cap.cancel.is_set() and time.monotonic() < guard:
                time.sleep(0.02)
            if cap.cancel.is_set():
                return
            errfile = tempfile.TemporaryFile()  # not a pipe: a chatty capture program never blocks on it
            try:
                proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=errfile)
            except OSError as exc:
                raise SpeechUnavailable(f"could not start the microphone capture {cmd[0]!r}: {exc}") from exc
            cap.proc = proc
            # The capture program stops itself after the window; this only ends one that hangs on a device.
            watchdog = threading.Timer(cap.timeout + 5.0, _end_process, (proc,))
            watchdog.daemon = True
            watchdog.start()
            stream = stt.stream() if isinstance(stt, VoskRecognizer) else None
            bytes_per_s = 2 * self.sample_rate
            limit = int(cap.timeout * bytes_per_s) // 2 * 2
            chunk = bytes_per_s // 10 // 2 * 2  # 0.1 s
            last_voice: int | None = None
            assert proc.stdout is not None
            while len(buf) < limit and not cap.cancel.is_set():
                data = proc.stdout.read(min(chunk, limit - len(buf)))
                if not data:
                    break
                buf += data
                if stream is None:
                    continue
                stream.accept(data[: len(data) // 2 * 2])
                if stream.partial():
                    last_voice = len(buf)
                elif stream.segments and last_voice is not None and (
                    len(buf) - last_voice >= self.end_silence * bytes_per_s
                ):
                    break  # the person has finished answering
            _end_process(proc)
            if cap.cancel.is_set():
                return
            errfile.seek(0)
            lines = errfile.read(8000).decode(errors="replace").strip().splitlines()
            errfile.close()
            stderr = lines[-1] if lines else ""  # ALSA's own chatter comes first; the program's verdict is last
            if not buf and proc.returncode != 0:  # it exited, or hung and was ended, without a sample
                raise SpeechUnavailable(
                    f"the microphone capture `{' '.join(cmd)}` failed (exit {proc.returncode}): {stderr or 'no output'}"
                    + (f"; check the capture device ({MIC_DEVICE_ENV}, `arecord -l` lists them)" if
                       self.recorder is None else "")
                )
            pcm = bytes(buf[: len(buf) // 2 * 2])
            if stream is not None:
                text = stream.finish()
            else:
                text = stt.transcribe(pcm, self.sample_rate) if pcm else ""
            if pcm:
                cap.wav = self.workdir / f"heard_{cap.n:04d}.wav"
                x = np.frombuffer(pcm, dtype="<i2").astype(np.float32) / 32768.0
                write_wav(cap.wav, x, self.sample_rate)
            cap.text = text
            self.heard_log.append((text, cap.wav))
        except BaseException as exc:  # noqa: BLE001 - handed to heard()
            cap.error = exc
        finally:
            if watchdog is not None:
                watchdog.cancel()
            if proc is not None:
                _end_process(proc)
            cap.done.set()


def _end_process(proc: subprocess.Popen) -> None:
    """Terminate ``proc`` (then kill it) unless it has exited."""
    if proc.poll() is not None:
        return
    proc.terminate()
    try:
        proc.wait(timeout=2.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=2.0)


def create_local_speech(**kwargs: object) -> LocalSpeech:
    """The robot's local speech engine (``speech_mode=local`` of :class:`reasonnav.ros.robot.RosRobot`).

    Args:
        **kwargs: :class:`LocalSpeech` arguments (defaults: play on the loudspeaker, capture with
            ``arecord`` from ``REASONNAV_MIC_DEVICE`` or the default device, model from
            ``REASONNAV_VOSK_MODEL`` loaded at the first listen).

    Raises:
        SpeechUnavailable: espeak-ng or a player for the loudspeaker is missing (a missing microphone
            program or model is only an error when listening is asked for).
    """
    return LocalSpeech(**kwargs)  # type: ignore[arg-type]


__all__ = [
    "VOSK_MODEL_ENV",
    "AudioDialogue",
    "Exchange",
    "LocalSpeech",
    "MIC_DEVICE_ENV",
    "Pyttsx3Speech",
    "SpeechError",
    "SpeechIn",
    "SpeechOut",
    "SpeechUnavailable",
    "Utterance",
    "VoskRecognizer",
    "VoskStream",
    "check_espeak",
    "create_local_speech",
    "find_vosk_model",
    "read_wav",
    "resample",
    "synthesize_resampled",
    "to_pcm16",
    "wav_duration",
    "write_wav",
]
