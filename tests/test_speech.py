"""Speech I/O: real espeak-ng synthesis through pyttsx3, audio helpers, Vosk error paths and recognition."""

from __future__ import annotations

import os
import shutil
import sys
import time
import wave

import numpy as np
import pytest

from reasonnav.speech import (
    VOSK_MODEL_ENV,
    AudioDialogue,
    Pyttsx3Speech,
    SpeechError,
    SpeechOut,
    SpeechUnavailable,
    VoskRecognizer,
    check_espeak,
    find_vosk_model,
    read_wav,
    resample,
    synthesize_resampled,
    wav_duration,
    write_wav,
)


def _espeak_missing() -> str | None:
    try:
        check_espeak()
    except SpeechUnavailable as exc:
        return str(exc)
    return None


_NO_ESPEAK = _espeak_missing()
needs_espeak = pytest.mark.skipif(
    _NO_ESPEAK is not None, reason=f"espeak-ng not installed (apt-get install espeak-ng libespeak-ng1): {_NO_ESPEAK}"
)
needs_vosk_model = pytest.mark.skipif(
    not os.environ.get(VOSK_MODEL_ENV),
    reason=f"no Vosk model: set {VOSK_MODEL_ENV} to an unpacked model such as vosk-model-small-en-us-0.15",
)

SENTENCE = "Go straight ahead about twenty metres, then turn left. It is the third door on your right."


def _voiced_fraction(x: np.ndarray, rate: int) -> float:
    """Share of 20 ms frames whose RMS is above -40 dBFS."""
    n = int(0.02 * rate)
    frames = x[: len(x) // n * n].reshape(-1, n)
    rms = np.sqrt((frames.astype(np.float64) ** 2).mean(axis=1))
    return float((rms > 0.01).mean())


@pytest.fixture(scope="module")
def tts(tmp_path_factory):
    if _NO_ESPEAK is not None:
        pytest.skip(f"espeak-ng not installed: {_NO_ESPEAK}")
    speech = Pyttsx3Speech(play=False, workdir=tmp_path_factory.mktemp("tts"))
    yield speech
    speech.close()


@needs_espeak
def test_synthesize_to_file_gives_real_speech(tts, tmp_path):
    path = tts.synthesize_to_file(SENTENCE, tmp_path / "directions.wav")
    x, rate = read_wav(path)
    duration = len(x) / rate
    print(f"{duration:.2f} s at {rate} Hz, voiced {_voiced_fraction(x, rate):.2f}, peak {np.abs(x).max():.2f}")
    with wave.open(str(path)) as w:
        assert w.getnchannels() == 1 and w.getsampwidth() == 2
    # 17 words at 175 wpm is ~6 s; allow a wide band for voices and pauses.
    assert 2.5 < duration < 12.0
    assert np.abs(x).max() > 0.1
    assert _voiced_fraction(x, rate) > 0.4
    # Speech has energy in the voice band (100 Hz - 4 kHz), not only DC or hiss.
    spec = np.abs(np.fft.rfft(x)) ** 2
    freqs = np.fft.rfftfreq(len(x), 1.0 / rate)
    band = spec[(freqs > 100) & (freqs < 4000)].sum() / spec.sum()
    assert band > 0.7


@needs_espeak
def test_longer_text_gives_longer_audio_and_rate_matters(tts, tmp_path):
    short = wav_duration(tts.synthesize_to_file("Turn left.", tmp_path / "short.wav"))
    long = wav_duration(tts.synthesize_to_file(SENTENCE, tmp_path / "long.wav"))
    assert long > 2.0 * short
    slow = Pyttsx3Speech(rate=110, play=False, workdir=tmp_path / "slow")
    try:
        slower = wav_duration(slow.synthesize_to_file(SENTENCE, tmp_path / "slow.wav"))
    finally:
        slow.close()
    assert slower > 1.2 * long


@needs_espeak
def test_say_runs_in_the_background(tts):
    assert isinstance(tts, SpeechOut)
    n0 = len(tts.utterances)
    tts.say("Hi, I am a delivery robot! How can I help you?")
    tts.say("Do you know where room 3027 is?")
    deadline = time.monotonic() + 30.0  # only a guard against a hang; not a timing assertion
    while tts.speaking() and time.monotonic() < deadline:
        time.sleep(0.01)
    assert not tts.speaking()
    assert tts.errors == []
    new = tts.utterances[n0:]
    assert [u.text for u in new] == [
        "Hi, I am a delivery robot! How can I help you?",
        "Do you know where room 3027 is?",
    ]
    assert all(u.wav.is_file() and u.duration > 0.5 for u in new)
    assert tts.last_duration == new[-1].duration


@needs_espeak
def test_bad_text_is_rejected(tts, tmp_path):
    with pytest.raises(SpeechError, match="nothing to say"):
        tts.say("   ")
    with pytest.raises(SpeechError, match="nothing to say"):
        tts.synthesize_to_file("", tmp_path / "x.wav")
    with pytest.raises(SpeechError, match="rate"):
        Pyttsx3Speech(rate=5)


def test_missing_espeak_is_explained():
    with pytest.raises(SpeechUnavailable, match="apt-get install espeak-ng"):
        check_espeak(libraries=("libreasonnav-no-such-espeak.so.1",))


@needs_espeak
def test_resampled_for_the_recognizer(tts, tmp_path):
    path = synthesize_resampled(tts, SENTENCE, tmp_path / "answer_16k.wav", 16000)
    x16, rate16 = read_wav(path)
    x22, rate22 = read_wav(tmp_path / "answer_16k_tts.wav")
    assert rate16 == 16000 and rate22 == 22050
    assert len(x16) / rate16 == pytest.approx(len(x22) / rate22, abs=0.01)
    assert _voiced_fraction(x16, rate16) == pytest.approx(_voiced_fraction(x22, rate22), abs=0.05)


def test_resample_keeps_pitch_and_removes_aliases():
    rate = 22050
    t = np.arange(rate) / rate
    tone = 0.5 * np.sin(2 * np.pi * 440.0 * t)
    y = resample(tone, rate, 16000)
    assert len(y) == 16000
    f = np.fft.rfftfreq(len(y), 1 / 16000)[np.argmax(np.abs(np.fft.rfft(y)))]
    assert f == pytest.approx(440.0, abs=2.0)
    high = 0.5 * np.sin(2 * np.pi * 10000.0 * t)  # above the new Nyquist (8 kHz): must be filtered out
    assert np.sqrt((resample(high, rate, 16000) ** 2).mean()) < 0.02
    with pytest.raises(SpeechError):
        resample(tone, 0, 16000)


def test_wav_round_trip_and_bad_files(tmp_path):
    x = (0.3 * np.sin(np.linspace(0, 200, 8000))).astype(np.float32)
    p = write_wav(tmp_path / "a.wav", x, 8000)
    y, rate = read_wav(p)
    assert rate == 8000 and np.allclose(x, y, atol=1e-4)
    (tmp_path / "junk.wav").write_bytes(b"not a wave file at all")
    with pytest.raises(SpeechError, match="not a readable PCM WAV"):
        read_wav(tmp_path / "junk.wav")
    with pytest.raises(FileNotFoundError):
        read_wav(tmp_path / "missing.wav")


def test_vosk_without_model_says_where_to_get_one(monkeypatch, tmp_path):
    monkeypatch.delenv(VOSK_MODEL_ENV, raising=False)
    with pytest.raises(SpeechUnavailable) as err:
        VoskRecognizer()
    msg = str(err.value)
    assert VOSK_MODEL_ENV in msg and "alphacephei.com/vosk/models" in msg and "vosk-model-small-en-us-0.15" in msg
    with pytest.raises(SpeechUnavailable, match="does not exist"):
        VoskRecognizer(tmp_path / "nope")
    monkeypatch.setenv(VOSK_MODEL_ENV, str(tmp_path))
    with pytest.raises(SpeechUnavailable, match="is not a Vosk model folder") as err:
        find_vosk_model()
    assert VOSK_MODEL_ENV in str(err.value)
    with pytest.raises(SpeechUnavailable):
        AudioDialogue()


@needs_espeak
@needs_vosk_model
def test_audio_dialogue_recognizes_synthesized_answer(tmp_path):
    dialogue = AudioDialogue(workdir=tmp_path)
    heard = dialogue.exchange(
        "Hi, I am a delivery robot! Do you know where room 3027 is?",
        "Turn left and go about ten metres, then it is the third door on your right.",
    )
    print("heard:", heard)
    assert "left" in heard and "right" in heard and "door" in heard
    ex = dialogue.exchanges[-1]
    assert ex.answer_wav is not None and ex.answer_duration > 1.0 and ex.question_duration > 1.0
    assert dialogue.exchange("Do you know where room 3027 is?", "") == ""


# ---------------------------------------------------------------------------------------------- LocalSpeech


def _no_programs_path(monkeypatch, tmp_path) -> None:
    """A PATH with no arecord / aplay on it (whatever this machine has installed)."""
    empty = tmp_path / "empty_bin"
    empty.mkdir(exist_ok=True)
    monkeypatch.setenv("PATH", str(empty))


@needs_espeak
def test_local_speech_says_with_real_synthesis(tmp_path):
    from reasonnav.speech import LocalSpeech

    with LocalSpeech(play=False, workdir=tmp_path) as speech:
        assert speech.heard() == ""  # nothing asked yet
        speech.say("Hi, I am a delivery robot! Do you know where room 3027 is?")
        assert speech.speaking()  # returns at once, still synthesizing
        deadline = time.monotonic() + 30.0  # only a guard against a hang; not a timing assertion
        while speech.speaking() and time.monotonic() < deadline:
            time.sleep(0.01)
        assert not speech.speaking() and speech.errors == []
        (utt,) = speech.tts.utterances
        x, rate = read_wav(utt.wav)
        assert utt.text.startswith("Hi, I am") and not utt.played
        assert 2.0 < len(x) / rate < 10.0 and _voiced_fraction(x, rate) > 0.4
        with pytest.raises(SpeechError, match="nothing to say"):
            speech.say("  ")


@needs_espeak
def test_local_speech_names_what_listening_lacks(monkeypatch, tmp_path):
    from reasonnav.speech import LocalSpeech

    monkeypatch.delenv(VOSK_MODEL_ENV, raising=False)
    _no_programs_path(monkeypatch, tmp_path)
    speech = LocalSpeech(play=False, workdir=tmp_path / "w")  # no model, no arecord: still constructs (lazy)
    try:
        for call in (lambda: speech.listen(5.0), speech.check_input):
            with pytest.raises(SpeechUnavailable) as err:
                call()
            msg = str(err.value)
            print(msg)
            assert "arecord" in msg and "alsa-utils" in msg and VOSK_MODEL_ENV in msg and "alphacephei" in msg
            assert "speaking still works" in msg
        assert speech.heard() == ""  # the failed listen started nothing
        with pytest.raises(SpeechError, match="timeout"):
            speech.listen(0.0)
    finally:
        speech.close()

    # A capture program but no model: only the model is named.
    with LocalSpeech(play=False, workdir=tmp_path / "w2", recorder=[sys.executable, "-c", "pass"]) as speech:
        with pytest.raises(SpeechUnavailable) as err:
            speech.listen(5.0)
        assert VOSK_MODEL_ENV in str(err.value) and "arecord" not in str(err.value)

    # A model folder but no arecord: only arecord is named, and the model is not loaded to find that out.
    model = tmp_path / "model"
    (model / "am").mkdir(parents=True)
    (model / "conf").mkdir()
    (model / "am" / "final.mdl").write_bytes(b"not a model")
    (model / "conf" / "mfcc.conf").write_text("--sample-frequency=16000\n")
    with LocalSpeech(play=False, workdir=tmp_path / "w3", model_dir=model) as speech:
        with pytest.raises(SpeechUnavailable, match="arecord") as err:
            speech.listen(5.0)
        assert "alphacephei" not in str(err.value)

    # A missing capture command given explicitly is named too.
    with LocalSpeech(play=False, workdir=tmp_path / "w4", model_dir=model, recorder=["no-such-recorder"]) as speech:
        with pytest.raises(SpeechUnavailable, match="'no-such-recorder' is not found"):
            speech.listen(5.0)


@needs_espeak
def test_local_speech_reports_a_model_that_does_not_load_from_heard(tmp_path):
    """listen() only checks what is cheap; the worker loads the model and heard() reports its failure."""
    from reasonnav.speech import LocalSpeech

    model = tmp_path / "model"
    (model / "am").mkdir(parents=True)
    (model / "conf").mkdir()
    (model / "am" / "final.mdl").write_bytes(b"not a model")
    (model / "conf" / "mfcc.conf").write_text("--sample-frequency=16000\n")
    with LocalSpeech(play=False, workdir=tmp_path / "w", model_dir=model, recorder=[sys.executable, "-c", "pass"]) as s:
        s.listen(3.0)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            try:
                if s.heard() is not None:
                    break
            except SpeechUnavailable as exc:
                assert "could not load the model" in str(exc) and str(model) in str(exc)
                break
            time.sleep(0.01)
        else:
            pytest.fail("heard() neither answered nor failed")
        with pytest.raises(SpeechUnavailable, match="could not load the model"):
            s.heard()


def test_local_speech_needs_a_loudspeaker_player(monkeypatch, tmp_path):
    """The factory RosRobot's speech_mode=local looks up: it plays on the loudspeaker, or says what is missing."""
    from reasonnav.speech import create_local_speech

    if _NO_ESPEAK is None:
        _no_programs_path(monkeypatch, tmp_path)
        with pytest.raises(SpeechUnavailable, match="none of aplay, paplay or play is installed.*alsa-utils"):
            create_local_speech()
    else:
        with pytest.raises(SpeechUnavailable, match="espeak"):
            create_local_speech()
    with pytest.raises(SpeechError, match="end_silence"):
        create_local_speech(play=False, end_silence=0)


@needs_espeak
@needs_vosk_model
def test_local_speech_hears_a_reply_through_a_capture_program(tmp_path):
    """The whole listening path with a real model: a capture subprocess streams a synthesized reply."""
    from reasonnav.speech import LocalSpeech

    with Pyttsx3Speech(play=False, workdir=tmp_path / "tts") as tts:
        reply = synthesize_resampled(tts, "Turn left, then it is the third door on your right.", tmp_path / "r.wav")
    # The "microphone": the reply then three seconds of silence, as raw 16-bit PCM on stdout.
    feeder = (
        "import sys, wave; w = wave.open(sys.argv[1]); sys.stdout.buffer.write(w.readframes(w.getnframes()));"
        "sys.stdout.buffer.write(bytes(2 * 16000 * 3)); sys.stdout.flush()"
    )
    with LocalSpeech(play=False, workdir=tmp_path / "w", recorder=[sys.executable, "-c", feeder, str(reply)]) as s:
        s.listen(15.0)
        assert s.heard() is None
        deadline = time.monotonic() + 60.0
        while s.heard() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        heard = s.heard()
        print("heard:", heard)
        assert heard and "left" in heard and "door" in heard
        text, wav = s.heard_log[-1]
        assert text == heard and wav is not None and wav_duration(wav) > 1.0


class _AudioLength:
    """Reports how much audio it was given.

    Vosk needs a model this machine may not have (the real recognizer is tested above when
    REASONNAV_VOSK_MODEL is set); this checks the capture path around it: the window, the
    saved audio, heard()'s None-then-answer contract and the capture program's failures.
    """

    def transcribe(self, audio: bytes, sample_rate: int = 16000) -> str:
        return f"{len(audio) / 2 / sample_rate:.1f} s"


_REALTIME_ZEROS = (  # a "microphone" giving silence in real time, 0.1 s at a time, until it is stopped
    "import sys, time\nwhile True:\n    sys.stdout.buffer.write(bytes(3200)); sys.stdout.flush(); time.sleep(0.1)"
)


def _wait_heard(speech) -> str:
    deadline = time.monotonic() + 30.0  # only a guard against a hang
    while time.monotonic() < deadline:
        text = speech.heard()
        if text is not None:
            return text
        time.sleep(0.01)
    raise AssertionError("heard() stayed None")


@needs_espeak
def test_local_speech_capture_window_and_failures(tmp_path):
    from reasonnav.speech import LocalSpeech

    with LocalSpeech(play=False, workdir=tmp_path, stt=_AudioLength(), recorder=[sys.executable, "-c",
                                                                                 _REALTIME_ZEROS]) as speech:
        speech.listen(1.0)
        assert speech.heard() is None  # the window is open
        assert _wait_heard(speech) == "1.0 s"  # closed after 1 s of audio
        text, wav = speech.heard_log[-1]
        assert text == "1.0 s" and wav_duration(wav) == pytest.approx(1.0)
        speech.listen(10.0)
        speech.listen(0.5)  # a new window drops the open one
        assert _wait_heard(speech) == "0.5 s" and len(speech.heard_log) == 2
        # After the robot stops speaking: the window opens once its own words are out.
        speech.say("Do you know where room 3027 is?")
        speech.listen(0.3)
        assert _wait_heard(speech) == "0.3 s" and not speech.speaking()

    failing = [sys.executable, "-c", "import sys; sys.stderr.write('ALSA lib chatter\\naudio open error: busy'); "
               "sys.exit(1)"]
    with LocalSpeech(play=False, workdir=tmp_path / "f", stt=_AudioLength(), recorder=failing) as speech:
        speech.listen(1.0)
        with pytest.raises(SpeechUnavailable, match=r"failed \(exit 1\): audio open error: busy"):
            _wait_heard(speech)


@needs_espeak
@pytest.mark.skipif(shutil.which("arecord") is None, reason="arecord not installed (apt-get install alsa-utils)")
def test_local_speech_records_with_arecord(tmp_path):
    """The real arecord command line, on ALSA's null device (silence; no sound card needed)."""
    from reasonnav.speech import LocalSpeech

    with LocalSpeech(play=False, workdir=tmp_path, stt=_AudioLength(), device="null") as speech:
        speech.listen(1.0)
        assert _wait_heard(speech) == "1.0 s"
    with LocalSpeech(play=False, workdir=tmp_path, stt=_AudioLength(), device="no-such-card") as speech:
        speech.listen(1.0)
        with pytest.raises(SpeechUnavailable, match="arecord.*failed.*REASONNAV_MIC_DEVICE"):
            _wait_heard(speech)
