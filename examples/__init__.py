"""The project's scripts (train, evaluate, study, render_scene), installed as ``spacearm_examples``.

Each runs as ``python examples/<name>.py`` from a checkout or as a console command after
``pip install``: ``spacearm-train``, ``spacearm-evaluate``, ``spacearm-study``, ``spacearm-render``.
"""
