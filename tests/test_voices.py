# ruff: noqa: RUF001, RUF003 (IPA letters are what is tested)
"""The bench's synthetic voices (app/sim/voices.py)."""


def test_kokoro_is_given_english_in_its_own_phonemes():
    from app.sim.voices import kokoro_phonemes

    # espeak-ng writes "pˈɪk ðə bˈɪɡ bˈo^ʊlt", "kˈænsə^l", "a^ɪ wɪl ʃˈɑːp lˈe^ɪɾɚ"; misaki's
    # fallback writes diphthongs as one capital, a syllabic l as ᵊl, drops length marks
    assert kokoro_phonemes("pick the big bolt") == "pˈɪk ðə bˈɪɡ bˈOlt"
    assert kokoro_phonemes("cancel") == "kˈænsᵊl"
    assert kokoro_phonemes("I will shop later") == "I wɪl ʃˈɑp lˈAɾəɹ"
