%   Hand-written trees for the golden model file test (tests/test_rules.py): a 3x3 model
%   with an action split at the root, nested cell splits, other branches, an action test
%   below the root, class and copy leaves, and cells without a tree.
%   Facts golden_tree(Cell, Tree); tests/test_rules.py gives them to tree:set_model_trees/2.

golden_tree(1,
    split(action,
          [ left-leaf(copy(2)),
            right-split(cell(5), [rock-leaf(copy(1)), tree-leaf(copy(1))], leaf(copy(3)))
          ],
          leaf(class(ground)))).
golden_tree(2, leaf(class(sand))).
golden_tree(3,
    split(cell(4), [rock-split(action, [up-leaf(class(rock))], leaf(copy(7)))], none)).
golden_tree(4, split(action, [down-leaf(class(rock))], leaf(class(water)))).
golden_tree(9,
    split(cell(6), [water-leaf(copy(9))],
          split(cell(8), [flower-leaf(class(flower)), sand-leaf(class(sand))], none))).
