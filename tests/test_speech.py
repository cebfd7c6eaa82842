"""Speech I/O: real espeak-ng synthesis through pyttsx3, audio helpers, Vosk error paths and recognition."""

from __future__ import annotations

import os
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
