"""A toy method, the one file a new method needs: NEAT whose genome is always one robot among
copies of the fittest genome so far (NEAT's ``champion`` team, without the option)."""

from conevo.experiments.methods import NeatMethod


class ToyMethod(NeatMethod):
    name = "toy"

    @staticmethod
    def keys() -> frozenset[str]:
        return NeatMethod.keys() - {"team"}

    @property
    def team(self) -> str:
        return "champion"

    def join_options(self) -> dict:
        return {}
