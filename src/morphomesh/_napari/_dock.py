"""What keeps a dock small, so that the viewer keeps its canvas: a scroll area napari docks
(`Scrolled`), sections that fold (`Collapsible`) and combo boxes narrower than their longest
choice (`compact`).

Annotations are real types (no ``from __future__ import annotations``): magicgui reads them at
run time.
"""

from magicgui.widgets import ComboBox, Container, FunctionGui, Label, PushButton
from qtpy.QtCore import QEvent, QObject
from qtpy.QtWidgets import QApplication, QComboBox, QWidget

#: A compact combo box shows this many characters of its choice (the list shows them whole).
COMBO_CHARS = 12


class Collapsible(Container):
    """A titled section that folds: a flat header button (▸ closed, ▾ open) over a container
    of `widgets` (labelled unless ``labels=False``), hidden while closed, when it takes no room
    in the dock."""

    def __init__(self, title: str, widgets, *, expanded: bool = False, tooltip: str = "",
                 labels: bool = True):  # fmt: skip
        self._title = title
        self.header = PushButton(text=title, tooltip=tooltip or f"show or hide {title}")
        self.body = Container(labels=labels, widgets=list(widgets))
        self.body.margins = (8, 0, 0, 4)
        super().__init__(labels=False, widgets=[self.header, self.body])
        self.margins = (0, 0, 0, 0)
        self.header.native.setFlat(True)
        self.header.native.setStyleSheet("text-align: left; font-weight: bold;")
        self.header.changed.connect(self.toggle)
        self.expanded = expanded

    @property
    def expanded(self) -> bool:
        """Whether the section is open."""
        return not self.body.native.isHidden()

    @expanded.setter
    def expanded(self, value: bool) -> None:
        self.body.visible = bool(value)
        self.header.text = f"{'▾' if value else '▸'} {self._title}"

    def toggle(self, *_) -> None:
        """Open a closed section, close an open one."""
        self.expanded = not self.expanded


def compact(widgets, chars: int = COMBO_CHARS) -> None:
    """Let the combo boxes among `widgets` (a widget or a container, searched through its
    sections) be narrower than their longest choice, which their list shows whole, so that a
    long choice (a layer's name, the connectivity rule in words) does not widen the dock; let
    the labels among them wrap."""
    for w in _leaves(widgets):
        if isinstance(w, ComboBox) and isinstance(w.native, QComboBox):
            w.native.setSizeAdjustPolicy(
                QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon
            )
            w.native.setMinimumContentsLength(chars)
            # a combo box keeps the minimum size it measured (a container measures it when the
            # box is inserted): a style change makes it measure again
            QApplication.sendEvent(w.native, QEvent(QEvent.Type.StyleChange))
        elif isinstance(w, Label):
            w.native.setWordWrap(True)


def _leaves(widgets):
    """The widgets that are no container in `widgets` (a widget, a container or a list)."""
    if isinstance(widgets, Container | list | tuple):
        for w in widgets:
            yield from _leaves(w)
    else:
        yield widgets


class Scrolled:
    """A scrollable magicgui container (``scrollable=True``) that napari docks with its scroll
    area.

    napari docks a magicgui widget's ``native``, which for ``scrollable=True`` is the widget
    holding the layout, not the scroll area around it (``root_native_widget``): docked, it
    would not scroll and would ask the window for its whole height. Here ``native`` is the
    scroll area, so the dock scrolls and asks for little height; ``inner`` is the widget
    holding the layout.
    """

    @property
    def native(self):
        return self.root_native_widget

    @property
    def inner(self) -> QWidget:
        """The widget holding the layout, in the scroll area."""
        return self.root_native_widget.widget()

    def fit_width(self) -> None:
        """The scroll area as wide as its content's minimum plus its scroll bar, now and
        whenever the content's layout changes (a section opens, a style or a text changes):
        magicgui sets it only as widgets are inserted, before the dock's style applies."""
        scroll = self.root_native_widget
        fit = scroll.findChild(_FitWidth)
        if fit is None:
            fit = _FitWidth(scroll)
            self.inner.installEventFilter(fit)
        fit.fit()


class _FitWidth(QObject):
    """Keeps a vertical scroll area as wide as its content's minimum plus its scroll bar."""

    def __init__(self, scroll):
        super().__init__(scroll)
        self._scroll = scroll

    def eventFilter(self, obj, event) -> bool:  # noqa: N802 (Qt's name)
        if event.type() in (QEvent.Type.LayoutRequest, QEvent.Type.Show):
            self.fit()
        return False

    def fit(self) -> None:
        scroll = self._scroll
        width = scroll.widget().minimumSizeHint().width()
        bar = scroll.verticalScrollBar().sizeHint().width()
        scroll.setMinimumWidth(width + bar + 2 * scroll.frameWidth())


class ScrolledContainer(Scrolled, Container):
    """A `Container` docked with its scroll area (see `Scrolled`), its widgets at the top."""

    def __init__(self, **kwargs):
        super().__init__(scrollable=True, **kwargs)
        self.inner.layout().addStretch(1)


class ScrolledFunctionGui(Scrolled, FunctionGui):
    """A `FunctionGui` docked with its scroll area (see `Scrolled`), its combo boxes
    compact."""

    def __init__(self, function, **kwargs):
        kwargs["scrollable"] = True
        super().__init__(function, **kwargs)
        self.inner.layout().addStretch(1)
        compact(self)
        self.fit_width()
