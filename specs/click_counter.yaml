name: click-counter
description: Count mouse clicks (report section 1.1).
inputs:
  is_clicked: Bool
signals:
  click_count:
    fold: is_clicked
    init: 0
    step: if is_clicked then click_count + 1 else click_count
outputs:
  count: click_count
