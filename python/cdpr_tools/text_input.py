"""Reading the operator's text files: UTF-8 only (the core's YAML reader and PyYAML agree on
nothing else), and a YAML error said in one line."""


class TextInputError(ValueError):
    """One line naming the file and why."""


def read_utf8(path):
    """The text of a UTF-8 file: TextInputError naming the file and why (it cannot be read,
    it is UTF-16/32 (byte-order mark), or its first bad byte)."""
    try:
        with open(path, "rb") as stream:
            data = stream.read()
    except OSError as error:
        raise TextInputError("%s: cannot read: %s" % (path, error.strerror or error))
    for bom, name in ((b"\xff\xfe\x00\x00", "UTF-32"), (b"\x00\x00\xfe\xff", "UTF-32"),
                      (b"\xff\xfe", "UTF-16"), (b"\xfe\xff", "UTF-16")):
        if data.startswith(bom):
            raise TextInputError("%s: %s text (its byte-order mark): save it as UTF-8" % (path, name))
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise TextInputError("%s: not UTF-8 text (byte 0x%02x at offset %d; Latin-1?): save it as"
                             " UTF-8" % (path, data[error.start], error.start))


def yaml_problem(error):
    """' line N: the problem' of a PyYAML error, in one line."""
    where = getattr(error, "problem_mark", None)
    line = " line %d:" % (where.line + 1) if where is not None else ""
    problem = getattr(error, "problem", None) or str(error)
    return "%s %s" % (line, " ".join(str(problem).split()))
